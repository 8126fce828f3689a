"""The operator's confirmation becomes naming words; nothing is taken without it."""

from __future__ import annotations

from covillm.catalog import load_catalog
from covillm.memory.confirm import confirmation_messages, is_confirmation
from covillm.perception.detections import DetectionsFile, Suggestion
from covillm.planning.planner import RulesPlanner
from covillm.synth.scenes import build_scene


def _suggested() -> DetectionsFile:
    sc = build_scene([("small gear", 100, 300), ("big circular pin", 520, 90)], load_catalog())
    data = sc.detections
    names = {1: "small gear", 2: "big circular pin"}
    dets = [d.model_copy(update={"suggestion": Suggestion(name=names[d.id], confidence=0.97)})
            for d in data.detections]
    return data.model_copy(update={"detections": dets})


def test_words() -> None:
    assert is_confirmation("Yes, as suggested.")
    assert is_confirmation("ok, gear first")
    assert not is_confirmation("the right one is the gear")
    assert not is_confirmation("the leftmost one is the small gear")


def test_no_confirmation_takes_nothing() -> None:
    data = _suggested()
    msgs, taken = confirmation_messages("part 1 is the small gear, then the pin", data)
    assert msgs == ["part 1 is the small gear, then the pin"] and not taken


def test_confirmation_plans_with_the_rules_planner() -> None:
    data = _suggested()
    msgs, taken = confirmation_messages(
        "Yes, as suggested. Assemble the small gear, then the big circular pin, in that order.",
        data,
    )
    assert taken and msgs[0] == "#1 is the small gear. #2 is the big circular pin."
    out = RulesPlanner().plan(data, msgs)
    assert out.ok, out.result
    assert [(s.component, s.detection_id) for s in out.result.steps] == [  # type: ignore[union-attr]
        ("small gear", 1), ("big circular pin", 2)]


def test_an_override_wins_over_a_suggestion() -> None:
    data = _suggested()
    msgs, _ = confirmation_messages(
        "yes, but #2 is the big rectangular pin. Assemble the small gear, then the big "
        "rectangular pin.", data)
    out = RulesPlanner().plan(data, msgs)
    assert out.ok, out.result
    assert [s.component for s in out.result.steps] == [  # type: ignore[union-attr]
        "small gear", "big rectangular pin"]


def test_trust_memory_takes_suggestions_without_words() -> None:
    data = _suggested()
    msgs, taken = confirmation_messages("small gear first, then the big circular pin", data,
                                        trust=True)
    assert taken and len(msgs) == 2
    assert RulesPlanner().plan(data, msgs).ok
