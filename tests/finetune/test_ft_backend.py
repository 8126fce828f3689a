"""The tuned SmolLM2 as planner backend: the reply language, loading, and planning through the
project's validator."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from covillm.catalog import load_catalog
from covillm.config import PlannerSettings
from covillm.finetune import dataset as ds
from covillm.finetune.ft_backend import (
    PARTS_OPEN,
    STEPS_OPEN,
    closes_fit,
    covers_fit,
    given_up,
    led_nowhere,
    names_fit,
    places_fit,
    quote_fits,
    reply_pattern,
    rest_pattern,
    unnamed_may_be,
)
from covillm.planning.llm.base import LLMUnavailableError
from covillm.planning.planner import PlanningError, make_planner
from covillm.planning.prompt import places_in, reply_schema, reply_text, words_in
from covillm.planning.validate import parse_reply, validate

regex = pytest.importorskip("regex")
CAT = load_catalog()


def test_reply_pattern_is_the_gold_language() -> None:
    cat = load_catalog()
    pat = regex.compile(reply_pattern(reply_schema([1, 2, 3], cat)))
    assert pat.fullmatch(reply_text(steps=[("small gear", 2), ("big circular pin", 1)]))
    assert pat.fullmatch(reply_text(question="Which part is the big gear?"))
    assert not pat.fullmatch(reply_text(steps=[("small gear", 4)]))  # id not detected
    assert not pat.fullmatch(reply_text(steps=[("hex bolt", 1)]))  # not a catalog name
    assert not pat.fullmatch(reply_text())  # ok without steps
    assert not pat.fullmatch(reply_text(steps=[("small gear", 2), ("big gear", 1),
                                               ("medium gear", 3), ("big gear", 1)]))  # > 3
    assert pat.fullmatch('{"status": "ok", "steps": [{"component": "sma', partial=True)
    for ex in ds.build_dataset(30):
        ids = [d.id for d in ex.scene.detections.detections]
        pat = regex.compile(reply_pattern(reply_schema(ids, cat), places_in(ex.messages[1][
            "content"])))
        assert pat.fullmatch(ex.messages[2]["content"]), ex.messages[2]["content"]


def test_reply_pattern_ties_each_place_to_its_detection() -> None:
    cat = load_catalog()
    places = {1: ["id 1", "leftmost"], 2: ["id 2", "rightmost", "right of #1"]}
    pat = regex.compile(reply_pattern(reply_schema([1, 2], cat), places))
    steps = [("small gear", 2), ("big gear", 1)]
    good = reply_text(steps=steps, parts=[("big gear", "leftmost", 1),
                                          ("small gear", "right of #1", 2)])
    assert pat.fullmatch(good)
    assert pat.fullmatch(reply_text(steps=steps))  # parts are optional
    assert not pat.fullmatch(reply_text(steps=steps, parts=[("big gear", "leftmost", 2),
                                                            ("small gear", "id 1", 1)]))
    assert not pat.fullmatch(reply_text(steps=steps, parts=[("big gear", "top-most", 1)]))
    # once the phrase is written the id is the only continuation
    head = '{"parts": [{"component": "big gear", "where": "right of #1'
    assert pat.fullmatch(head + '", "detection_id": 2', partial=True)
    assert not pat.fullmatch(head + '", "detection_id": 1', partial=True)


def test_rest_of_a_reply_takes_nothing_twice_and_steps_follow_the_parts() -> None:
    names = load_catalog().names()
    places = {1: ["id 1", "leftmost"], 2: ["id 2", "rightmost"], 3: ["id 3"]}
    parts = [("big gear", "leftmost", 1), ("small gear", "id 2", 2)]
    good = reply_text(steps=[("small gear", 2), ("big gear", 1)], parts=parts,
                      said=["little cog", "big gear"], quotes=["the left one is the big gear",
                                                               "#2 = small cog"])
    # at every point of the gold reply, the rebuilt language still admits all of it
    for k in range(len(PARTS_OPEN), len(good) + 1):
        rest = rest_pattern(good[:k], names, places)
        assert rest is not None and regex.fullmatch(rest, good), good[:k]
    one = good[: good.index("}, ") + 3]  # the first part written
    rest = regex.compile(rest_pattern(one, names, places) or "")
    assert not rest.fullmatch(one + '{"component": "big gear"', partial=True)  # component twice
    assert not rest.fullmatch(one + '{"component": "small gear", "where": "leftmost',
                              partial=True)  # detection 1 twice
    assert rest.fullmatch(one + '{"component": "small gear", "where": "id 3', partial=True)
    head = good[: good.index(STEPS_OPEN) + len(STEPS_OPEN)]
    steps = regex.compile(rest_pattern(head, names, places) or "")
    assert steps.fullmatch(good)
    assert not steps.fullmatch(head + '{"component": "medium gear"', partial=True)  # no part
    assert not steps.fullmatch(head + '{"component": "big gear", "detection_id": 2', partial=True)
    first = good[: good.index("}", len(head)) + 1]
    again = regex.compile(rest_pattern(first, names, places) or "")
    assert not again.fullmatch(first + ', {"said": "x", "component": "small gear"', partial=True)
    assert rest_pattern(reply_text(steps=[("small gear", 2)]), names, places) is None


def test_quotes_are_copied_from_the_operator() -> None:
    words = "Operator: The leftmost one is the big gear. #2 = small cgo. Put in the cog, then gear."
    head = PARTS_OPEN + '{"said": "'
    assert quote_fits(head + "The leftmost one", words)
    assert quote_fits(head + "#2 = small cgo", words)  # typos and all
    assert not quote_fits(head + "#2 = small cog", words)  # corrected: not what was said
    one = head + 'The leftmost one is the big gear", "component": "big gear", "where": "id 1", ' \
        '"detection_id": 1}, {"said": "'
    assert not quote_fits(one + 'The leftmost one is the big gear"', words)  # quoted twice
    assert not quote_fits(one + 'The leftmost one is the big gear.', words)  # or a piece of it
    assert not quote_fits(one + 'the big gear', words)
    assert not quote_fits(one + 'The', words)  # its only "The" is taken
    assert quote_fits(one + 'the cog', words)  # elsewhere in the words
    assert not quote_fits(head + "The leftmost one is the big gear. #2", words)  # one clause
    assert not quote_fits(head + "the cog, then", words)
    later = head + '#2 = small cgo", "component": "small gear", "where": "id 2", ' \
        '"detection_id": 2}, {"said": "'
    assert not quote_fits(later + "The leftmost", words)  # parts quote in the words' order
    assert quote_fits(later + "the cog", words)
    assert not quote_fits(head + 'The leftmost one is the big ge"', words)  # whole words
    assert not quote_fits(head + "he leftmost", words)
    assert quote_fits(one + '#2 = small cgo"', words)
    steps = one + '#2 = small cgo", "component": "small gear", "where": "id 2", ' \
        '"detection_id": 2}], ' + STEPS_OPEN + '{"said": "'
    done = 'cog", "component": "small gear", "detection_id": 2}, '
    assert quote_fits(steps + done + '{"said": "gear"', words)
    assert not quote_fits(steps + "little cog", words)
    # every gold reply of the dataset copies its request's words, and its parts describe them
    for ex in ds.build_dataset(30):
        gold, words = ex.messages[2]["content"], words_in(ex.messages[1]["content"])
        assert all(quote_fits(gold[:k], words, CAT) for k in range(len(gold) + 1)), gold
        assert covers_fit(gold, words, CAT), gold


def test_parts_describe_every_placed_clause_in_order() -> None:
    cat = load_catalog()
    words = ("The leftmost one is the big gear. Detection 2 is a small cog. Put in the cog, "
             "then the big gear. The one on the right: pin")
    head = PARTS_OPEN + '{"said": "'
    assert quote_fits(head + "The leftmost one is the big gear", words, cat)
    assert not quote_fits(head + "Detection 2", words, cat)  # skips the leftmost one
    assert quote_fits(head + "Detection 2", words)  # (without a catalog: order only)
    first = head + 'The leftmost one is the big gear", "component": "big gear", "where": ' \
        '"leftmost", "detection_id": 1}, {"said": "'
    assert not quote_fits(first + "the cog", words, cat)  # skips "Detection 2"
    two = first + 'Detection 2 is a small cog", "component": "small gear", "where": "id 2", ' \
        '"detection_id": 2}'
    assert quote_fits(two + ', {"said": "the cog', words, cat)  # says no place: may be passed
    assert not covers_fit(two + "], ", words, cat)  # "the one on the right" is undescribed
    assert covers_fit(two + ', {"said": "The one on the right: pin", "component": '
                      '"small circular pin", "where": "rightmost", "detection_id": 3}], ',
                      words, cat)
    assert covers_fit(two, words, cat)  # parts not closed yet


def test_steps_follow_the_words_order_unless_told_otherwise() -> None:
    steps = PARTS_OPEN + '{"said": "x", "component": "big gear", "where": "id 1", ' \
        '"detection_id": 1}], ' + STEPS_OPEN + '{"said": "'
    words = "x. Assemble the gear first, then the pin."
    done = 'pin", "component": "small circular pin", "detection_id": 2}, {"said": "'
    assert quote_fits(steps + "gear", words) and quote_fits(steps + "pin", words)
    assert not quote_fits(steps + done + "gear", words)  # the gear was said first
    assert quote_fits(steps + done + "gear", words.replace("first, then", "after"))
    three = "x. Assemble the gear first, then the pin, then the cog."
    gear = 'gear", "component": "big gear", "detection_id": 1}, {"said": "'
    assert quote_fits(steps + gear + "cog", three)  # without a catalog: order only
    assert not quote_fits(steps + gear + "cog", three, CAT)  # skips "then the pin"
    assert quote_fits(steps + gear + "pin", three, CAT)
    assert quote_fits(steps + "pin", three, CAT)  # the first step may begin anywhere


def test_components_follow_their_quotes() -> None:
    cat = load_catalog()
    names = cat.names()
    places = {1: ["id 1", "leftmost"], 2: ["id 2", "rightmost"], 3: ["id 3"]}
    parts = [("big gear", "leftmost", 1), ("small circular pin", "id 2", 2)]
    good = reply_text(steps=[("small circular pin", 2), ("big gear", 1)], parts=parts,
                      said=["round peg", "cog"], quotes=["the left one is the big gear",
                                                         "#2 = little round pin"])

    def fits(text: str) -> bool:
        return names_fit(text, regex.compile(rest_pattern(text, names, places) or ""), cat)

    assert all(fits(good[:k]) for k in range(len(PARTS_OPEN), len(good) + 1))
    part = PARTS_OPEN + '{"said": "the left one is the big gear", "component": "'
    assert fits(part + "big g") and not fits(part + "small circular pin")
    head = good[: good.index(STEPS_OPEN) + len(STEPS_OPEN)]
    assert not fits(head + '{"said": "round peg", "component": "big gear')  # a pin, not a gear
    assert fits(head + '{"said": "round peg", "component": "small')
    assert fits(head + '{"said": "round pe')  # no name yet
    assert not fits(head + '{"said": "big gear and the round peg')  # a step is one name
    assert not fits(head + '{"said": "the", "component": "')  # ... and not none
    assert fits(head + '{"said": "2", "component": "')  # but a detection's number will do
    first = good[: good.index("}", len(head)) + 1] + ', {"said": "'
    assert not fits(first + "little round pin")  # planned already: this quote leads nowhere
    assert fits(first + "cog")
    # the gold replies of the dataset fit wherever a quote or component ends
    for ex in ds.build_dataset(12, seed=3):
        gold, user = ex.messages[2]["content"], ex.messages[1]["content"]
        if not gold.startswith(PARTS_OPEN):
            continue
        for k in [k for k in range(len(PARTS_OPEN), len(gold)) if gold[k] == '"']:
            pat = rest_pattern(gold[:k], names, places_in(user))
            assert pat is not None and names_fit(gold[:k], regex.compile(pat), cat), gold[:k]


def test_a_clause_that_names_no_part_is_about_one_the_operator_named() -> None:
    cat = load_catalog()
    names = cat.names()
    places = {1: ["id 1", "leftmost"], 2: ["id 2", "rightmost"], 3: ["id 3"]}
    words = "The leftmost one is the big gear. Assemble the gear, then the small round pin."
    assert unnamed_may_be(words, set(), cat) == (frozenset({"big gear", "small circular pin"}),)
    head = PARTS_OPEN + '{"said": "Detection 2", "component": "'
    pat = regex.compile(rest_pattern(head, names, places) or "")
    assert names_fit(head + "small circular pin", pat, cat, words)
    assert not names_fit(head + "medium g", pat, cat, words)  # named only as "the gear"
    assert not names_fit(head + "big rectangular pin", pat, cat, words)  # never named
    assert names_fit(head + "big rectangular pin", pat, cat)  # no words given: no rule
    # once the parts named for sure are taken, "the gear" may be any gear
    two = PARTS_OPEN + '{"said": "The leftmost one is the big gear", "component": "big gear", ' \
        '"where": "leftmost", "detection_id": 1}, {"said": "the small round pin", ' \
        '"component": "small circular pin", "where": "id 2", "detection_id": 2}, ' \
        '{"said": "Detection 3", "component": "'
    pat = regex.compile(rest_pattern(two, names, places) or "")
    assert names_fit(two + "medium g", pat, cat, words)
    assert not names_fit(two + "big rectangular pin", pat, cat, words)


def test_an_entry_closes_only_into_what_is_left() -> None:
    names = load_catalog().names()
    places = {1: ["id 1"], 2: ["id 2"]}
    reply = reply_text(steps=[("small gear", 2), ("big gear", 1)],
                       parts=[("big gear", "id 1", 1), ("small gear", "id 2", 2)])
    last = reply.rindex("}]")  # the second step's close
    assert closes_fit(reply[: last + 1], names, places)
    assert closes_fit(reply[: last + 2], names, places)
    assert not closes_fit(reply[: last + 1] + ", {", names, places)  # a third step of two parts
    one = reply.index("}", reply.index(STEPS_OPEN))
    assert closes_fit(reply[: one + 1] + ", {", names, places)  # one step left: fine


def test_places_follow_their_quotes() -> None:
    cat = load_catalog()
    names = cat.names()
    places = {1: ["id 1", "top-most", "above #2"], 2: ["id 2", "2nd from top", "below #1"],
              3: ["id 3", "bottom-most", "below #2", "below #1"]}

    def fits(text: str) -> bool:
        return places_fit(text, regex.compile(rest_pattern(text, names, places) or ""), cat,
                          places)

    part = PARTS_OPEN + '{"said": "the second from the top is a gear", "component": "big gear"'
    assert fits(part) and fits(part + ', "where": "2nd')
    assert fits(part + ', "where": "2nd from top"')
    assert not fits(part + ', "where": "top')  # the second is not the top-most
    assert not fits(part + ', "where": "b')
    nowhere = PARTS_OPEN + '{"said": "the second from the left is a gear"'
    assert not fits(nowhere)  # no detection is 2nd from left: the quote cannot close
    one = PARTS_OPEN + '{"said": "the top one is a pin", "component": "big circular pin", ' \
        '"where": "top-most", "detection_id": 1}, {"said": "the part below the gear", ' \
        '"component": "small gear", "where": "'
    assert not fits(one + "below #1")  # #1 is a pin, not a gear
    assert not fits(one + "bottom")  # the clause says below something, not lowest
    below_pin = one.replace("below the gear", "below the pin")
    assert fits(below_pin + "below #1")
    gear = PARTS_OPEN + '{"said": "the second from the top is a gear", "component": "big gear", ' \
        '"where": "2nd from top", "detection_id": 2}, {"said": "the one below the gear", ' \
        '"component": "small circular pin", "where": "'
    assert fits(gear + "below #2")
    assert not fits(gear + "below #1")  # the gear is #2: not a part still to be placed


def test_a_quote_that_led_nowhere_is_not_written_again() -> None:
    head = STEPS_OPEN + '{"said": "'
    assert given_up(head + "big circ") == (len(head), "big circ")  # the quote being written
    done = head + 'big circular pin", "component": "'
    assert given_up(done) == (len(head), "big circular pin")  # dead end after it
    assert given_up(done + 'big circular pin", "detection_id": 2}, {"said": "') == \
        (len(head), "big circular pin")  # no next quote can begin: the last one is given up
    assert given_up(STEPS_OPEN) is None
    dead = {head: {"big circular"}}
    assert led_nowhere(head + "big circular pin", dead)
    assert led_nowhere(head + 'big circular", "component', dead)
    assert not led_nowhere(head + "big round pin", dead)
    assert not led_nowhere("x" + head + "big circular pin", dead)  # elsewhere in the reply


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
