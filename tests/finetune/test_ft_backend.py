"""The tuned SmolLM2 as planner backend: the reply language, loading, and planning through the
project's validator."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from covillm.catalog import load_catalog
from covillm.config import PlannerSettings
from covillm.finetune import dataset as ds
from covillm.finetune.ft_backend import reply_pattern
from covillm.planning.llm.base import LLMUnavailableError
from covillm.planning.planner import PlanningError, make_planner
from covillm.planning.prompt import reply_schema, reply_text
from covillm.planning.validate import parse_reply, validate

regex = pytest.importorskip("regex")


def test_reply_pattern_is_the_gold_language() -> None:
    cat = load_catalog()
    pat = regex.compile(reply_pattern(reply_schema([1, 2, 3], cat)))
    assert pat.fullmatch(reply_text(steps=[("small gear", 2), ("big circular pin", 1)]))
    assert pat.fullmatch(reply_text(question="Which part is the big gear?"))
    assert not pat.fullmatch(reply_text(steps=[("small gear", 4)]))  # id not detected
    assert not pat.fullmatch(reply_text(steps=[("hex bolt", 1)]))  # not a catalog name
    assert not pat.fullmatch(reply_text())  # ok without steps
    assert pat.fullmatch('{"status": "ok", "steps": [{"component": "sma', partial=True)
    for ex in ds.build_dataset(30):
        ids = [d.id for d in ex.scene.detections.detections]
        pat = regex.compile(reply_pattern(reply_schema(ids, cat)))
        assert pat.fullmatch(ex.messages[2]["content"]), ex.messages[2]["content"]


def test_local_ft_needs_an_adapter(tmp_path: Path) -> None:
    settings = PlannerSettings(planner="local-ft", finetuned_adapter=str(tmp_path / "none"))
    with pytest.raises(LLMUnavailableError, match="no LoRA adapter"):
        make_planner(None, settings)
    assert issubclass(LLMUnavailableError, PlanningError)


@pytest.mark.slow
def test_plan_with_the_adapter_through_the_validator(tiny_adapter: tuple[Path, Any]) -> None:
    out, _ = tiny_adapter
    settings = PlannerSettings(planner="local-ft", finetuned_adapter=str(out), retries=1,
                               timeout_s=120)
    planner = make_planner(None, settings)
    assert planner.name == "local-ft"
    ex = ds.test_example(0, n_parts=2)
    outcome = planner.plan(ex.scene.detections, ex.words)
    assert 1 <= outcome.attempts <= 2
    first = planner.calls[0]
    assert first.mode == "grammar"
    reply = parse_reply(first.text)  # constrained decoding: always a complete reply
    ids = {d.id for d in ex.scene.detections.detections}
    assert all(s.detection_id in ids for s in reply.steps)
    if outcome.ok:
        assert validate(outcome.raw or "", ex.scene.detections, ex.words, load_catalog()).ok
