"""Fine-tuning examples: format, gold replies the guard accepts, tokens, test-scene leakage."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from covillm.catalog import load_catalog
from covillm.finetune import FinetuneError
from covillm.finetune import dataset as ds
from covillm.planning.prompt import build_messages, reply_text
from covillm.planning.validate import validate


@pytest.fixture(scope="module")
def examples() -> list[ds.Example]:
    return ds.build_dataset(40, seed=0)


def test_examples_are_the_planners_prompt_plus_gold(examples: list[ds.Example]) -> None:
    cat = load_catalog()
    for ex in examples:
        assert [m["role"] for m in ex.messages] == ["system", "user", "assistant"]
        assert ex.messages[:2] == build_messages(ex.scene.detections, ex.words, cat)
        gold = ex.messages[2]["content"]
        assert validate(gold, ex.scene.detections, ex.words, cat).ok
        if ex.expected is None:
            assert json.loads(gold)["status"] == "clarify"
            assert json.loads(gold)["question"]
        else:
            reply = json.loads(gold)
            parts = [(p["component"], p["where"], p["detection_id"]) for p in reply["parts"]]
            said = [s["said"] for s in reply["steps"]]
            quotes = [p["said"] for p in reply["parts"]]
            assert all(q for q in quotes)
            assert gold == reply_text(steps=ex.expected, parts=parts, said=said, quotes=quotes)
            assert sorted((c, i) for c, _, i in parts) == sorted(ex.expected)
            assert ex.expected == ex.scene.expected_steps()
            bare = ds.example(ex.seed, cat, trace=False).messages
            assert bare[:2] == ex.messages[:2]
            assert bare[2]["content"] == reply_text(steps=ex.expected)
        assert 2 <= len(ex.scene.detections.detections) <= 4


def test_mix_of_impossible_requests() -> None:
    kinds = [ds.example(s).kind for s in range(200)]
    share = sum(k != "plan" for k in kinds) / len(kinds)
    assert 0.07 < share < 0.3
    assert len({k for k in kinds if k != "plan"}) >= 4


def test_reproducible_and_file_round_trip(tmp_path: Path, examples: list[ds.Example]) -> None:
    assert ds.build_dataset(5, seed=3)[2].messages == ds.example(5).messages
    path = tmp_path / "train.jsonl"
    assert ds.write_jsonl(path, examples) == len(examples)
    rows = ds.read_jsonl(path)
    assert rows == [{"messages": e.messages} for e in examples]
    report = ds.check_file(path)
    assert report.ok, report.errors
    assert report.n == 40 and report.leaked == 0
    assert 500 < report.mean_tokens < ds.OPENAI_EXAMPLE_TOKEN_LIMIT
    assert ds.val_path(path) == tmp_path / "train.val.jsonl"


def test_planted_test_example_is_caught(examples: list[ds.Example]) -> None:
    rows = [e.to_json() for e in examples]
    rows.insert(7, ds.test_example(5).to_json())
    report = ds.check_rows(rows)
    assert not report.ok
    assert report.leaked == 1
    assert any("example 8" in e and "evaluation" in e for e in report.errors)


def test_training_and_test_ranges_are_disjoint() -> None:
    train = {ds.example_key(e.messages) for e in ds.build_dataset(100)}
    assert not train & ds.test_keys(100)
    with pytest.raises(FinetuneError, match="reserved for evaluation"):
        ds.build_dataset(10, seed=ds.TEST_SEED_BASE - 5)


def test_check_flags_broken_rows(examples: list[ds.Example]) -> None:
    rows = [e.to_json() for e in examples[:12]]
    bad_role = json.loads(json.dumps(rows[0]))
    bad_role["messages"][0]["role"] = "developer"
    bad_json = json.loads(json.dumps(rows[1]))
    bad_json["messages"][2]["content"] = '{"status": "ok", "steps": ['
    bad_id = json.loads(json.dumps(rows[2]))
    bad_id["messages"][2]["content"] = reply_text(steps=[("small gear", 9)])
    extra_key = dict(rows[3], weight=1)
    report = ds.check_rows([bad_role, bad_json, bad_id, extra_key, *rows[4:]], n_test=0)
    text = "\n".join(report.errors)
    assert "example 1: roles" in text
    assert "example 2: assistant reply: your reply is not valid JSON" in text
    assert "example 3: assistant reply: detection id 9" in text
    assert "example 4: a row is exactly" in text
    assert ds.check_rows(rows[:5], n_test=0).errors[0].startswith("5 examples")


def test_token_limit_and_counter(examples: list[ds.Example]) -> None:
    count, name = ds.token_counter()
    assert name in ("smollm2", "approx chars/3")
    n = ds.example_tokens(examples[0].messages, count)
    assert n > len(examples[0].messages[0]["content"]) / 6
    report = ds.check_rows([e.to_json() for e in examples[:10]], n_test=0, token_limit=n - 1,
                           count=count)
    assert any("tokens > limit" in e for e in report.errors)


def test_read_jsonl_errors(tmp_path: Path) -> None:
    with pytest.raises(FinetuneError, match="not found"):
        ds.read_jsonl(tmp_path / "nope.jsonl")
    (tmp_path / "bad.jsonl").write_text('{"messages": []}\nnot json\n')
    with pytest.raises(FinetuneError, match=r"bad\.jsonl:2: not JSON"):
        ds.read_jsonl(tmp_path / "bad.jsonl")
