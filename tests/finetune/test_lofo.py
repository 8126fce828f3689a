"""Leave one phrase family out: the adapter is trained without the family and scored on it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from covillm.config import PlannerSettings
from covillm.finetune import FinetuneError
from covillm.finetune.lofo import HeldOutRun, adapter_for, held_out_cases


def test_held_out_cases_are_that_family_only() -> None:
    got = held_out_cases("chain", 4)
    assert len(got) == 4 and {r.family for _, r in got} == {"chain"}
    assert held_out_cases("chain", 4)[0][1].messages == got[0][1].messages  # reproducible


def test_a_given_adapter_is_used_as_it_is(tmp_path: Path) -> None:
    (tmp_path / "rows").mkdir()
    (tmp_path / "rows" / "adapter_config.json").write_text("{}")
    assert adapter_for("rows", tmp_path, HeldOutRun(), gguf=False) == (tmp_path / "rows", False)
    assert not (tmp_path / "train-without-rows.jsonl").exists()  # nothing trained
    with pytest.raises(FinetuneError, match="unknown phrase family"):
        adapter_for("nope", tmp_path, HeldOutRun(), gguf=False)


@pytest.mark.slow
def test_bench_trains_without_the_family_and_scores_it(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("peft")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # the saved system prompt
    pytest.importorskip("llama_cpp")
    from bench.grounding import lofo_rows

    settings = PlannerSettings(retries=0, timeout_s=600)
    run = HeldOutRun(examples=6, steps=2, rank=4, threads=1, precision="fp32")
    rows = list(lofo_rows("local-ft-gguf", settings, tmp_path, run, ["rows"], 1, False))
    assert [(r.planner, r.set, r.n) for r in rows] == [("local-ft-gguf (lofo)", "held out: rows",
                                                        1)]
    assert 0.0 <= rows[0].accuracy <= 1.0 and rows[0].median_ms > 0
    assert (tmp_path / "rows" / "adapter_config.json").is_file()
    assert (tmp_path / "rows" / "adapter.gguf").is_file()
    log = json.loads((tmp_path / "rows" / "train_log.json").read_text())
    assert len(log["losses"]) == 2
    train = (tmp_path / "train-without-rows.jsonl").read_text().splitlines()
    assert len(train) == 6
