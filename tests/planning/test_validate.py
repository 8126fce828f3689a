"""The validator: no reply that breaks a rule ever becomes an ok plan."""

from __future__ import annotations

import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covillm.catalog import load_catalog
from covillm.grounding import Cues, Issue, ground
from covillm.grounding.cues import IssueCode
from covillm.grounding.spatial import points_of, singled_out
from covillm.planning.plan import PlannerReply, ReplyStep
from covillm.planning.prompt import reply_text
from covillm.planning.validate import validate
from covillm.synth.scenes import build_scene

CATALOG = load_catalog()
SCENE = build_scene([("small gear", 100, 300), ("big circular pin", 520, 90),
                     ("small rectangular pin", 180, 420)], CATALOG)
TEXT = ("The leftmost one is the small gear, the one at the top right is a big round pin, the part "
        "below the gear is the small rectangular pin. Assemble the gear first, then the square "
        "pin, then the round pin.")
CUES = ground(SCENE.detections, [TEXT], CATALOG).cues
GOOD = [("small gear", 1), ("small rectangular pin", 3), ("big circular pin", 2)]


def reply(steps: list[tuple[str, int]], status: str = "ok", question: str = "") -> PlannerReply:
    return PlannerReply(status=status,
                        steps=[ReplyStep(component=c, detection_id=d) for c, d in steps],
                        question=question)


def codes(r: object) -> set[str]:
    v = validate(r, SCENE.detections, TEXT, CATALOG, cues=CUES)
    assert (v.plan is None) == bool(v.findings) or v.clarify is not None
    return {f.code for f in v.findings}


def test_the_right_reply_becomes_a_plan_with_slots_and_pick_positions() -> None:
    v = validate(reply(GOOD), SCENE.detections, TEXT, CATALOG)  # cues computed from the text
    assert v.ok and v.plan is not None
    assert [(s.step, s.component, s.target) for s in v.plan.steps] == [
        (1, "small gear", "shaft_small"), (2, "small rectangular pin", "rect_8"),
        (3, "big circular pin", "round_16")]
    assert v.plan.steps[0].pick_base_m == SCENE.detections.by_id(1).base_m
    # base_m absent in the detections: the plan still validates, without pick positions
    bare = SCENE.detections.model_copy(deep=True)
    for d in bare.detections:
        d.base_m = None
    v2 = validate(reply(GOOD), bare, TEXT, CATALOG, cues=CUES)
    assert v2.plan is not None and v2.plan.steps[0].pick_base_m is None


def test_each_rule_has_its_finding() -> None:
    assert codes("{not json") == {"schema"}
    assert codes({"status": "ok", "steps": [{"component": "small gear"}], "question": ""}) == {
        "schema"}
    assert codes(reply([], "clarify", "  ")) == {"empty_question"}
    assert codes(reply([], "clarify", "Which one is the gear?")) == set()
    assert "no_steps" in codes(reply([]))
    assert "unknown_detection" in codes(reply([("small gear", 9), *GOOD[1:]]))
    assert "duplicate_detection" in codes(reply([("small gear", 1), ("small rectangular pin", 1),
                                                 ("big circular pin", 2)]))
    assert "unknown_component" in codes(reply([("hex bolt", 1), *GOOD[1:]]))
    assert "unknown_component" in codes(reply([("small cog", 1), *GOOD[1:]]))  # synonym: no
    assert "duplicate_component" in codes(reply([*GOOD, ("small gear", 1)]))
    assert "missing_component" in codes(reply(GOOD[:2]))
    assert "not_instructed" in codes(reply([*GOOD[:2], ("big gear", 2)]))
    assert codes(reply([GOOD[1], GOOD[0], GOOD[2]])) == {"wrong_order"}
    assert "cue_mismatch" in codes(reply([("small gear", 3), ("small rectangular pin", 1),
                                          ("big circular pin", 2)]))


def test_parts_hold_the_steps_to_places_of_the_localization_list() -> None:
    places = singled_out(points_of(SCENE.detections))
    assert "leftmost" in places[1] and "below #1" in places[3]
    parts = [("small gear", "leftmost", 1), ("big circular pin", "id 2", 2),
             ("small rectangular pin", "below #1", 3)]
    assert codes(reply_text(steps=GOOD, parts=parts)) == set()
    # a place that names another detection
    wrong = [("small gear", "leftmost", 1), ("big circular pin", "below #1", 2), parts[2]]
    v = validate(reply_text(steps=GOOD, parts=wrong), SCENE.detections, TEXT, CATALOG, cues=CUES)
    assert {f.code for f in v.findings} == {"unsupported_place"}
    assert "that is detection 3" in v.feedback()
    # steps that disagree with the parts, or leave one out
    swapped = [("small gear", 1), ("small rectangular pin", 2), ("big circular pin", 3)]
    assert "trace_mismatch" in codes(reply_text(steps=swapped, parts=parts))
    assert "trace_mismatch" in codes(reply_text(steps=GOOD, parts=parts[:2]))
    assert codes(reply_text(steps=GOOD, parts=[*parts[:2], ("small rectangular pin", "id 3",
                                                             3)])) == set()


def test_the_trace_quotes_the_operator_verbatim() -> None:
    parts = [("small gear", "leftmost", 1), ("big circular pin", "top-right corner", 2),
             ("small rectangular pin", "below #1", 3)]
    quotes = ["The leftmost one is the small gear", "the one at the top right is a big round pin",
              "the part"]
    said = ["gear", "square pin", "round pin"]
    ok = reply_text(steps=GOOD, parts=parts, quotes=quotes)
    assert codes(ok) == set()
    assert codes(reply_text(steps=GOOD, parts=parts, quotes=[q.upper() for q in quotes])) == set()
    made_up = reply_text(steps=GOOD, parts=parts, quotes=[*quotes[:2], "the tiny square peg"])
    assert codes(made_up) == {"misquote"}
    twice = reply_text(steps=GOOD, parts=parts, quotes=[*quotes[:2], quotes[0]])
    v = validate(twice, SCENE.detections, TEXT, CATALOG, cues=CUES)
    assert "misquote" in {f.code for f in v.findings} and "two of your parts" in v.feedback()
    assert codes(reply_text(steps=GOOD, said=["small gear", "pin", "hex bolt"])) == {"misquote"}
    assert codes(reply_text(steps=GOOD, said=said)) == set()


def test_each_quote_names_its_component() -> None:
    parts = [("small gear", "leftmost", 1), ("big circular pin", "top-right corner", 2),
             ("small rectangular pin", "below #1", 3)]
    # the steps quote the order's names; the second and third swapped
    swapped = reply_text(steps=GOOD, said=["gear", "round pin", "square pin"])
    v = validate(swapped, SCENE.detections, TEXT, CATALOG, cues=CUES)
    assert {f.code for f in v.findings} == {"misnamed"} and v.plan is None
    assert "'round pin' for the small rectangular pin" in v.feedback()
    quotes = ["The leftmost one is the small gear", "the one at the top right is a big round pin",
              "the part below the gear is the small rectangular pin"]
    said = ["gear", "square pin", "round pin"]
    assert codes(reply_text(steps=GOOD, parts=parts, quotes=quotes, said=said)) == set()
    # the third clause names the gear and the square pin, so it may be about either: the first
    # two swapped are not
    wrong = reply_text(steps=GOOD, parts=parts, quotes=[quotes[1], quotes[0], quotes[2]])
    assert "misnamed" in codes(wrong)


def test_each_place_is_what_its_quote_says() -> None:
    quotes = ["The leftmost one is the small gear", "the one at the top right is a big round pin",
              "the part below the gear is the small rectangular pin"]

    def parts(first: str, third: str) -> str:
        return reply_text(steps=GOOD, quotes=quotes, parts=[
            ("small gear", first, 1), ("big circular pin", "top-right corner", 2),
            ("small rectangular pin", third, 3)])

    assert codes(parts("leftmost", "below #1")) == set()
    v = validate(parts("top-left corner", "below #1"), SCENE.detections, TEXT, CATALOG, cues=CUES)
    # part 1 lies middle left: the top-left corner is empty (no part is listed there) and the
    # quote says "leftmost", so the place is both unsupported and not what the words say
    assert {f.code for f in v.findings} == {"misplaced", "unsupported_place"}
    assert "'top-left corner'" in v.feedback()
    assert codes(parts("leftmost", "below #2")) == {"misplaced"}  # #2 is no gear
    assert codes(parts("leftmost", "bottom-most")) == {"misplaced"}  # below the gear, not lowest


def test_findings_read_as_feedback_for_a_retry() -> None:
    v = validate(reply([GOOD[1], GOOD[0], GOOD[2]]), SCENE.detections, TEXT, CATALOG, cues=CUES)
    text = v.feedback()
    assert "[wrong_order]" in text and "small gear → small rectangular pin" in text


def test_an_impossible_request_accepts_only_a_question() -> None:
    text = "Part 1 is the small gear. Assemble the small gear and the hex bolt."
    v = validate(reply([("small gear", 1)]), SCENE.detections, text, CATALOG)
    assert "request_blocked" in {f.code for f in v.findings} and v.plan is None
    ok = validate(reply([], "clarify", "What is a hex bolt?"), SCENE.detections, text, CATALOG)
    assert ok.ok and ok.clarify is not None


NAMES = [*CATALOG.names(), "hex bolt", "small cog", "", "SMALL GEAR"]
steps_st = st.lists(st.tuples(st.sampled_from(NAMES), st.integers(-2, 8)), max_size=6)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(steps=steps_st, status=st.sampled_from(["ok", "clarify"]), question=st.text(max_size=20))
def test_random_replies_never_sneak_through(steps: list[tuple[str, int]], status: str,
                                            question: str) -> None:
    v = validate(reply(steps, status, question), SCENE.detections, TEXT, CATALOG, cues=CUES)
    if v.plan is not None:
        # the only executable plan is the one the words describe
        assert [(s.component, s.detection_id) for s in v.plan.steps] == GOOD
    if status == "clarify":
        assert v.plan is None
        assert (v.clarify is not None) == bool(question.strip())


@settings(max_examples=100, deadline=None)
@given(perm=st.permutations(GOOD), drop=st.integers(0, 3), swap_ids=st.booleans())
def test_mutated_good_replies_fail(perm: list[tuple[str, int]], drop: int, swap_ids: bool) -> None:
    steps = list(perm)
    if drop < len(steps) and drop > 0:
        steps = steps[:-drop]
    if swap_ids and len(steps) >= 2:
        (c0, d0), (c1, d1) = steps[0], steps[1]
        steps[0], steps[1] = (c0, d1), (c1, d0)
    v = validate(reply(steps), SCENE.detections, TEXT, CATALOG, cues=CUES)
    assert (v.plan is not None) == (steps == GOOD)


@settings(max_examples=100, deadline=None)
@given(raw=st.one_of(
    st.text(max_size=40),
    st.dictionaries(st.sampled_from(["status", "steps", "question", "extra"]),
                    st.one_of(st.none(), st.integers(), st.text(max_size=5),
                              st.lists(st.dictionaries(st.sampled_from(
                                  ["component", "detection_id"]), st.one_of(
                                  st.integers(0, 4), st.sampled_from(NAMES))), max_size=3))),
))
def test_malformed_replies_are_schema_findings(raw: object) -> None:
    text = raw if isinstance(raw, str) else json.dumps(raw)
    v = validate(text, SCENE.detections, TEXT, CATALOG, cues=CUES)
    assert v.plan is None or [(s.component, s.detection_id) for s in v.plan.steps] == GOOD


def test_where_the_grounder_did_not_understand_it_guards_without_capping() -> None:
    # the grounder understood the gear and the square pin but not the words about the round pin
    text = ("The leftmost one is the small gear, the part below the gear is the small rectangular "
            "pin, and the big round pin is the fellow up at the far corner. Assemble the gear "
            "first, then the square pin, then the round pin.")
    cues = ground(SCENE.detections, [text], CATALOG).cues
    assert cues.unsure and not cues.blocking and "big circular pin" not in cues.assignments
    v = validate(reply(GOOD), SCENE.detections, text, CATALOG, cues=cues)
    assert v.ok and v.plan is not None
    assert v.plan.review == ["step 1: the small gear (part 1)",
                             "step 2: the small rectangular pin (part 3)",
                             "step 3: the big circular pin (part 2)"]
    # the confident cues still hold: the order, and where it placed the parts it understood
    swapped = [GOOD[1], GOOD[0], GOOD[2]]
    assert "wrong_order" in {f.code for f in validate(reply(swapped), SCENE.detections, text,
                                                       CATALOG, cues=cues).findings}
    moved = [("small gear", 2), ("small rectangular pin", 3), ("big circular pin", 1)]
    assert "cue_mismatch" in {f.code for f in validate(reply(moved), SCENE.detections, text,
                                                        CATALOG, cues=cues).findings}


def test_a_part_beyond_the_instructed_ones_only_where_words_went_unread() -> None:
    unread = Issue(IssueCode.UNPARSED, "I did not understand 'and the other fellow'.",
                   blocking=False)
    partial = Cues(assignments={"small gear": 1}, instructed=("small gear",), ordered=False,
                   issues=(unread,))
    v = validate(reply(GOOD), SCENE.detections, TEXT, CATALOG, cues=partial)
    assert v.plan is not None and len(v.plan.review) == 3
    full = Cues(assignments={"small gear": 1}, instructed=("small gear",), ordered=False)
    got = validate(reply(GOOD), SCENE.detections, TEXT, CATALOG, cues=full)
    assert got.plan is None and "not_instructed" in {f.code for f in got.findings}
    # a hard rule stays absolute either way
    twice = validate(reply([("small gear", 1), ("big circular pin", 1)]), SCENE.detections,
                     TEXT, CATALOG, cues=partial)
    assert "duplicate_detection" in {f.code for f in twice.findings}


def test_every_part_but_those_left_out() -> None:
    row = build_scene([("big gear", 90, 240), ("small circular pin", 250, 250),
                       ("medium rectangular pin", 410, 245), ("small gear", 570, 250)], CATALOG)
    said = ("The leftmost part is the big gear and the rightmost part is the small gear. "
            "Assemble everything except the two in the middle, left to right.")
    cues = ground(row.detections, [said], CATALOG).cues
    assert cues.all_parts and cues.left_out == (2, 3)
    ok = validate(reply([("big gear", 1), ("small gear", 4)]), row.detections, said, CATALOG,
                  cues=cues)
    assert ok.ok
    short = validate(reply([("big gear", 1)]), row.detections, said, CATALOG, cues=cues)
    assert "missing_component" in {f.code for f in short.findings}
