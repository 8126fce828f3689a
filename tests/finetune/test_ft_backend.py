"""The tuned SmolLM2 as planner backend: loading, and planning through the project's validator
(the reply language and its rules: test_reply_rules.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from covillm.catalog import load_catalog
from covillm.config import PlannerSettings
from covillm.finetune import dataset as ds
from covillm.planning.llm.base import LLMUnavailableError
from covillm.planning.planner import PlanningError, make_planner
from covillm.planning.prompt import reply_schema
from covillm.planning.validate import parse_reply, validate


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


@pytest.mark.slow
def test_the_opening_weighs_asking_against_planning(tiny_adapter: tuple[Path, Any]) -> None:
    from covillm.finetune.ft_backend import OPENINGS, TransformersBackend

    out, _ = tiny_adapter
    ex = ds.test_example(1, n_parts=2)
    ids = [d.id for d in ex.scene.detections.detections]
    schema = reply_schema(ids, load_catalog())
    plans = TransformersBackend(out, timeout_s=120, max_new_tokens=24, clarify_margin=50.0)
    text = plans.complete(ex.messages[:2], schema, ids).text
    assert set(plans.openings) == set(OPENINGS) and not text.startswith(OPENINGS["ask"])
    asks = TransformersBackend(out, timeout_s=120, max_new_tokens=24, clarify_margin=-50.0)
    assert asks.complete(ex.messages[:2], schema, ids).text.startswith(OPENINGS["ask"])
    assert asks.openings == pytest.approx(plans.openings, abs=1e-3)
