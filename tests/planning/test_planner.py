"""Planners: rules (grounder + validator), the factory, and auto's fallback rules."""

from __future__ import annotations

import sys
from collections.abc import Sequence

import pytest

from covillm.catalog import load_catalog
from covillm.config import PlannerSettings
from covillm.grounding.cues import GroundingError
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Clarify, Plan, PlanStep
from covillm.planning.planner import (
    AutoPlanner,
    Planner,
    PlanningError,
    PlanOutcome,
    RulesPlanner,
    make_planner,
)
from covillm.synth.scenes import build_scene

CATALOG = load_catalog()
SCENE = build_scene([("small gear", 100, 300), ("big circular pin", 520, 90),
                     ("small rectangular pin", 180, 420)], CATALOG)


def test_rules_planner_plans_and_asks() -> None:
    p = RulesPlanner(CATALOG)
    out = p.plan(SCENE.detections, ["Part 1 is the small gear, part 2 the big round pin.",
                                    "Assemble the round pin, then the gear."])
    assert isinstance(out.result, Plan) and out.ok
    assert [(s.component, s.detection_id, s.target) for s in out.result.steps] == [
        ("big circular pin", 2, "round_16"), ("small gear", 1, "shaft_small")]
    assert out.latency_s > 0 and out.prompt_tokens == 0 and out.completion_tokens == 0
    assert out.to_json()["status"] == "ok"
    q = p.plan(SCENE.detections, ["Part 1 is the small gear. Assemble the gear and the spring."])
    assert isinstance(q.result, Clarify) and "spring" in q.result.question
    assert q.reply is not None and q.reply.status == "clarify"
    with pytest.raises(GroundingError):
        p.plan(SCENE.detections, [" "])


def test_factory() -> None:
    assert isinstance(make_planner("rules"), RulesPlanner)
    assert isinstance(make_planner(None, PlannerSettings()), RulesPlanner)  # default offline
    assert isinstance(make_planner("auto"), AutoPlanner)
    with pytest.raises(PlanningError, match="unknown planner"):
        make_planner("gpt9")


def test_llm_planners_fail_clearly_when_their_module_is_missing(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import covillm.planning

    monkeypatch.setitem(sys.modules, "covillm.planning.llm_planner", None)
    # an earlier import leaves the submodule as a package attribute, which `from … import` uses
    monkeypatch.delattr(covillm.planning, "llm_planner", raising=False)
    with pytest.raises(PlanningError, match="llm_planner"):
        make_planner("openai")


class _FakeLLM(Planner):
    """A stand-in LLM planner that returns a fixed plan (as a validated LLM planner would)."""

    name = "fake"

    def __init__(self) -> None:
        self.calls = 0

    def plan(self, detections: DetectionsFile, messages: Sequence[str]) -> PlanOutcome:
        self.calls += 1
        steps = [PlanStep(step=1, component="small gear", detection_id=1, target="shaft_small")]
        return PlanOutcome(result=Plan(steps=steps), planner=self.name, latency_s=0.5,
                           prompt_tokens=100, completion_tokens=20)


def test_auto_uses_the_llm_only_for_words_the_rules_did_not_understand() -> None:
    llm = _FakeLLM()
    auto = AutoPlanner(RulesPlanner(CATALOG), lambda: llm)
    ok = auto.plan(SCENE.detections, ["Part 1 is the small gear. Assemble the small gear."])
    assert ok.ok and llm.calls == 0 and ok.planner == "auto"
    blocked = auto.plan(SCENE.detections, ["Part 1 is the small gear. Assemble the hex bolt."])
    assert not blocked.ok and llm.calls == 0  # impossible request: no LLM can fix it
    # words the parser did not understand (two names, one place): the LLM is asked, validated
    odd = ["The small gear and the big round pin are on the left and the right respectively. "
           "Assemble the small gear."]
    rules = RulesPlanner(CATALOG).plan(SCENE.detections, odd)
    assert not rules.ok and rules.cues is not None and not rules.cues.blocking
    out = auto.plan(SCENE.detections, odd)
    assert llm.calls == 1 and out.ok and out.planner == "auto:fake"
    assert out.latency_s >= 0.5 and out.prompt_tokens == 100


def test_auto_without_an_llm_keeps_the_rules_question() -> None:
    def no_llm() -> Planner:
        raise PlanningError("no backend")

    auto = AutoPlanner(RulesPlanner(CATALOG), no_llm)
    out = auto.plan(SCENE.detections, ["The small gear and the big round pin are on the left and "
                                       "the right respectively. Assemble the small gear."])
    assert not out.ok and auto.note is not None and "no backend" in auto.note
