"""The decoding rules of the tuned model: each general rule holds (a test fails when it is
removed), and no rule of the generator's phrasing is left (clauses, order, coverage, places read
from the words)."""

from __future__ import annotations

import pytest

from covillm.catalog import load_catalog
from covillm.finetune import dataset as ds
from covillm.finetune.reply_rules import (
    PARTS_OPEN,
    STEPS_OPEN,
    closes_fit,
    given_up,
    led_nowhere,
    names_fit,
    quote_fits,
    reply_fits,
    reply_pattern,
    rest_pattern,
)
from covillm.planning.prompt import places_in, reply_schema, reply_text, words_in

regex = pytest.importorskip("regex")
CAT = load_catalog()
NAMES = CAT.names()
PLACES = {1: ["id 1", "leftmost", "top-most"], 2: ["id 2", "rightmost", "2nd from top"],
          3: ["id 3", "bottom-most"]}


def fits(text: str, words: str, places: dict[int, list[str]] = PLACES) -> bool:
    """Every rule, as the decoder applies them (the language rebuilt for what is left)."""
    pattern = rest_pattern(text, NAMES, places) or reply_pattern(
        reply_schema(sorted(places), CAT), places)
    return reply_fits(text, regex.compile(pattern), words, NAMES, places, CAT)


def part(said: str, component: str, where: str, i: int) -> str:
    return (f'{{"said": "{said}", "component": "{component}", "where": "{where}", '
            f'"detection_id": {i}}}')


# rule 1: the schema ---------------------------------------------------------------------------
def test_reply_pattern_is_the_gold_language() -> None:
    pat = regex.compile(reply_pattern(reply_schema([1, 2, 3], CAT)))
    assert pat.fullmatch(reply_text(steps=[("small gear", 2), ("big circular pin", 1)]))
    assert pat.fullmatch(reply_text(question="Which part is the big gear?"))
    assert not pat.fullmatch(reply_text(steps=[("small gear", 4)]))  # id not detected
    assert not pat.fullmatch(reply_text(steps=[("hex bolt", 1)]))  # not a catalog name
    assert not pat.fullmatch(reply_text())  # ok without steps
    assert not pat.fullmatch(reply_text(steps=[("small gear", 2), ("big gear", 1),
                                               ("medium gear", 3), ("big gear", 1)]))  # > 3
    assert not pat.fullmatch(reply_text(question='say "which"'))  # no quotes in a question
    assert pat.fullmatch('{"status": "ok", "steps": [{"component": "sma', partial=True)
    for ex in ds.build_dataset(30):
        ids = [d.id for d in ex.scene.detections.detections]
        pat = regex.compile(reply_pattern(reply_schema(ids, CAT), places_in(ex.messages[1][
            "content"])))
        assert pat.fullmatch(ex.messages[2]["content"]), ex.messages[2]["content"]


# rule 2: a place is a phrase of that id's line ------------------------------------------------
def test_reply_pattern_ties_each_place_to_its_detection() -> None:
    places = {1: ["id 1", "leftmost"], 2: ["id 2", "rightmost", "right of #1"]}
    pat = regex.compile(reply_pattern(reply_schema([1, 2], CAT), places))
    steps = [("small gear", 2), ("big gear", 1)]
    good = reply_text(steps=steps, parts=[("big gear", "leftmost", 1),
                                          ("small gear", "right of #1", 2)])
    assert pat.fullmatch(good)
    assert pat.fullmatch(reply_text(steps=steps))  # parts are optional
    assert not pat.fullmatch(reply_text(steps=steps, parts=[("big gear", "leftmost", 2),
                                                            ("small gear", "id 1", 1)]))
    assert not pat.fullmatch(reply_text(steps=steps, parts=[("big gear", "top-most", 1)]))
    head = '{"parts": [{"component": "big gear", "where": "right of #1'
    assert pat.fullmatch(head + '", "detection_id": 2', partial=True)
    assert not pat.fullmatch(head + '", "detection_id": 1', partial=True)


# rule 3: nothing twice, the steps are the parts -----------------------------------------------
def test_rest_of_a_reply_takes_nothing_twice_and_steps_follow_the_parts() -> None:
    places = {1: ["id 1", "leftmost"], 2: ["id 2", "rightmost"], 3: ["id 3"]}
    parts = [("big gear", "leftmost", 1), ("small gear", "id 2", 2)]
    good = reply_text(steps=[("small gear", 2), ("big gear", 1)], parts=parts,
                      said=["little cog", "big gear"], quotes=["the left one is the big gear",
                                                               "#2 = small cog"])
    for k in range(len(PARTS_OPEN), len(good) + 1):
        rest = rest_pattern(good[:k], NAMES, places)
        assert rest is not None and regex.fullmatch(rest, good), good[:k]
    one = good[: good.index("}, ") + 3]
    rest = regex.compile(rest_pattern(one, NAMES, places) or "")
    assert not rest.fullmatch(one + '{"component": "big gear"', partial=True)  # component twice
    assert not rest.fullmatch(one + '{"component": "small gear", "where": "leftmost',
                              partial=True)  # detection 1 twice
    assert rest.fullmatch(one + '{"component": "small gear", "where": "id 3', partial=True)
    head = good[: good.index(STEPS_OPEN) + len(STEPS_OPEN)]
    steps = regex.compile(rest_pattern(head, NAMES, places) or "")
    assert steps.fullmatch(good)
    assert not steps.fullmatch(head + '{"component": "medium gear"', partial=True)  # no part
    assert not steps.fullmatch(head + '{"component": "big gear", "detection_id": 2', partial=True)
    first = good[: good.index("}", len(head)) + 1]
    again = regex.compile(rest_pattern(first, NAMES, places) or "")
    assert not again.fullmatch(first + ', {"said": "x", "component": "small gear"', partial=True)
    assert rest_pattern(reply_text(steps=[("small gear", 2)]), NAMES, places) is None


def test_an_entry_closes_only_into_what_is_left() -> None:
    places = {1: ["id 1"], 2: ["id 2"]}
    reply = reply_text(steps=[("small gear", 2), ("big gear", 1)],
                       parts=[("big gear", "id 1", 1), ("small gear", "id 2", 2)])
    last = reply.rindex("}]")
    assert closes_fit(reply[: last + 1], NAMES, places)
    assert closes_fit(reply[: last + 2], NAMES, places)
    assert not closes_fit(reply[: last + 1] + ", {", NAMES, places)  # a third step of two parts
    one = reply.index("}", reply.index(STEPS_OPEN))
    assert closes_fit(reply[: one + 1] + ", {", NAMES, places)  # one step left: fine


# rule 4: quotes are the operator's words ------------------------------------------------------
def test_quotes_are_verbatim_whole_word_pieces_of_the_words() -> None:
    words = "Operator: The leftmost one is the big gear. #2 = small cgo. Put in the cog, then gear."
    head = PARTS_OPEN + '{"said": "'
    assert quote_fits(head + "The leftmost one", words)
    assert quote_fits(head + "#2 = small cgo", words)  # typos and all
    assert not quote_fits(head + "#2 = small cog", words)  # corrected: not what was said
    assert not quote_fits(head + "the leftmost one", words)  # verbatim, case included
    assert not quote_fits(head + "he leftmost", words)  # begins inside a word
    assert not quote_fits(head + 'The leftmost one is the big ge"', words)  # ends inside one
    assert quote_fits(head + "The leftmost one is the big ge", words)  # (still being written)
    one = head + 'The leftmost one is the big gear", "component": "big gear", "where": "id 1", ' \
        '"detection_id": 1}, {"said": "'
    assert not quote_fits(one + 'The leftmost one is the big gear"', words)  # two parts, one quote
    assert quote_fits(one + 'the big gear"', words)  # another piece (overlapping) is another quote
    steps = one + '#2 = small cgo", "component": "small gear", "where": "id 2", ' \
        '"detection_id": 2}], ' + STEPS_OPEN + '{"said": "'
    assert quote_fits(steps + 'the big gear"', words)  # a step may quote what a part quoted
    assert not quote_fits(steps + "little cog", words)
    for ex in ds.build_dataset(30):
        gold, w = ex.messages[2]["content"], words_in(ex.messages[1]["content"])
        assert all(quote_fits(gold[:k], w) for k in range(len(gold) + 1)), gold


def test_no_rule_of_the_generators_phrasing_is_left() -> None:
    words = ("um so the pin, the round one, that goes last. the big gear is on the left, "
             "then the pin sits at the right. put the gear in first")
    head = PARTS_OPEN + '{"said": "'
    # a quote may run across a comma and "then" (no clause rule)
    assert fits(head + "the big gear is on the left, then the pin", words)
    # parts may be described in any order, and a part's words need not say a place
    pin = part("the pin sits at the right", "big circular pin", "rightmost", 2)
    assert fits(head + pin[len('{"said": "'):] + ', {"said": "the big gear is on the left', words)
    assert fits(head + 'put the gear in first"', words)
    # the place is the model's choice among the id's phrases (not read from the words here)
    assert fits(head + 'the pin sits at the right", "component": "big circular pin", '
                '"where": "top-most"', words)
    # steps may quote in any order, and "last"/"first" switch nothing off
    gear = part("the big gear is on the left", "big gear", "leftmost", 1)
    steps = PARTS_OPEN + pin + ", " + gear + "], " + STEPS_OPEN
    assert fits(steps + '{"said": "the gear", "component": "big gear", "detection_id": 1}, '
                '{"said": "um so the pin', words)
    # ... but every rule still holds: a quote is the words, nothing is planned twice
    assert not fits(head + "the pin sits on the right", words)
    two = steps + '{"said": "the gear", "component": "big gear", "detection_id": 1}, '
    assert not fits(two + '{"said": "the pin", "component": "big gear"', words)
    full = two + '{"component": "big circular pin", "detection_id": 2}'
    assert fits(full, words) and not fits(full + ", {", words)
    # as the decoder holds it: the language narrowed before the last step closed
    early = regex.compile(rest_pattern(two, NAMES, PLACES) or "")
    assert early.fullmatch(full + ", {", partial=True)
    assert not reply_fits(full + ", {", early, words, NAMES, PLACES, CAT)
    # a quote given up at this point is not begun again there
    assert not reply_fits(two + '{"said": "the p', early, words, NAMES, PLACES, CAT,
                          {two + '{"said": "': {"the p"}})
    # a step's quote may name two parts or none
    assert fits(steps + '{"said": "the big gear is on the left", "component": "big gear"', words)
    assert fits(steps + '{"said": "that goes last", "component": "big circular pin"', words)


# rule 5: a quote's component is one it names --------------------------------------------------
def test_components_follow_their_quotes() -> None:
    words = "the left one is the big gear, #2 = little round pin, the thing at the bottom"
    part_head = PARTS_OPEN + '{"said": "the left one is the big gear", "component": "'
    assert fits(part_head + "big g", words)
    assert not fits(part_head + "small circular pin", words)  # the quote names a big gear
    assert not names_fit(part_head + "small circular pin", regex.compile(".*"), CAT)
    # a quote that names no part may be any part
    unnamed = PARTS_OPEN + '{"said": "the thing at the bottom", "component": "'
    assert fits(unnamed + "medium gear", words) and fits(unnamed + "big rectangular pin", words)
    # a quote whose only named part is taken cannot close (the decoder then gives it up)
    taken = PARTS_OPEN + part("#2 = little round pin", "small circular pin", "id 2", 2) + \
        ', {"said": "little round pin'
    assert fits(taken, words) and not fits(taken + '"', words)
    for ex in ds.build_dataset(12, seed=3):
        gold, user = ex.messages[2]["content"], ex.messages[1]["content"]
        if not gold.startswith(PARTS_OPEN):
            continue
        for k in [k for k in range(len(PARTS_OPEN), len(gold)) if gold[k] == '"']:
            pat = rest_pattern(gold[:k], NAMES, places_in(user))
            assert pat is not None and names_fit(gold[:k], regex.compile(pat), CAT), gold[:k]


# the decoder's bookkeeping ---------------------------------------------------------------------
def test_a_quote_that_led_nowhere_is_not_written_again() -> None:
    head = STEPS_OPEN + '{"said": "'
    assert given_up(head + "big circ") == (len(head), "big circ")
    done = head + 'big circular pin", "component": "'
    assert given_up(done) == (len(head), "big circular pin")
    assert given_up(done + 'big circular pin", "detection_id": 2}, {"said": "') == \
        (len(head), "big circular pin")
    assert given_up(STEPS_OPEN) is None
    dead = {head: {"big circular"}}
    assert led_nowhere(head + "big circular pin", dead)
    assert led_nowhere(head + 'big circular", "component', dead)
    assert not led_nowhere(head + "big round pin", dead)
    assert not led_nowhere("x" + head + "big circular pin", dead)


def test_every_familys_gold_keeps_every_rule() -> None:
    from covillm.synth.families import family_names

    traced = 0
    for ex in ds.build_dataset(40, seed=900, families=family_names()):
        gold, user = ex.messages[2]["content"], ex.messages[1]["content"]
        words, places = words_in(user), places_in(user)
        ids = sorted(places)
        if not gold.startswith(PARTS_OPEN):
            pat = regex.compile(reply_pattern(reply_schema(ids, CAT), places))
            assert pat.fullmatch(gold), gold
            continue
        traced += 1
        for k in [k for k in range(len(PARTS_OPEN), len(gold) + 1)
                  if k == len(gold) or gold[k] in '",}']:
            pat = regex.compile(rest_pattern(gold[:k], NAMES, places) or "")
            assert reply_fits(gold[:k], pat, words, NAMES, places, CAT), (ex.family, gold[:k])
    assert traced >= 15
