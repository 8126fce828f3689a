"""Whether a localization phrase says what a quoted clause says."""

from __future__ import annotations

import json

from covillm.catalog import load_catalog
from covillm.finetune import dataset as ds
from covillm.grounding.placing import (
    anchors,
    listed_rank,
    may_place,
    placed_clauses,
    rank_phrases,
    says_place,
)
from covillm.planning.prompt import words_in

CAT = load_catalog()


def test_a_place_must_be_what_the_clause_says() -> None:
    said = "The second part from the top is the big round pin"
    assert may_place(said, "2nd from top", CAT)
    assert not may_place(said, "top-most", CAT)  # an ordinal is not the extreme
    assert not may_place(said, "2nd from bottom", CAT)
    assert may_place("The thrd from the left: big circular pin", "3rd from left", CAT)  # typo
    assert not may_place("the third part from the right is the large square pin",
                         "3rd from left", CAT)
    assert may_place("The part furthest to the right is the tiny cog", "rightmost", CAT)
    assert may_place("the one at the lower left is a gear", "bottom-left corner", CAT)
    assert not may_place("the one at the lower left is a gear", "top-left corner", CAT)
    assert may_place("The left one in the top row: big gear", "left in top row", CAT)
    assert not may_place("The small cog is in the top row on the left", "left in bottom row", CAT)
    assert may_place("the large cog is the biggest part", "largest", CAT)
    assert not may_place("The mid-size round pin is the smallest part", "id 4", CAT)
    assert may_place("Object 2 is the small rectangular pin", "id 2", CAT)
    assert may_place("The one in the centre: gear", "middle", CAT)


def test_relations_name_their_anchor() -> None:
    said = "The part to the right of the gear = middle-sized circular pin"
    assert may_place(said, "right of #4", CAT, {4: "medium gear"})
    assert not may_place(said, "right of #1", CAT, {1: "medium rectangular pin"})  # no gear
    assert may_place(said, "right of #1", CAT)  # anchor not placed yet: not checked
    assert not may_place(said, "left of #4", CAT, {4: "medium gear"})
    assert not may_place("The big gear is at the bottom", "next to #3", CAT)
    between = "The one between the small square peg and the middle-sized rectangle pin = gear"
    both = {1: "small rectangular pin", 4: "medium rectangular pin", 3: "big circular pin"}
    assert may_place(between, "between #1 and #4", CAT, both)
    assert not may_place(between, "between #1 and #3", CAT, both)
    assert may_place("the part left of #3 is the cog", "left of #3", CAT, {3: "big gear"})
    assert anchors("between #1 and #4") == (1, 4) and anchors("above #2") == (2,)
    assert anchors("leftmost") == ()


def test_an_anchor_already_placed_is_the_one_meant() -> None:
    said = "The one above the gear: big round pin"
    bound = {2: "medium gear", 4: "small rectangular pin"}
    assert may_place(said, "above #2", CAT, bound, component="big circular pin")
    assert not may_place(said, "above #1", CAT, bound, component="big circular pin")
    assert may_place(said, "above #1", CAT, bound)  # without the part placed: not checked
    no_gear = {4: "small rectangular pin"}
    assert may_place(said, "above #1", CAT, no_gear, component="big circular pin")
    # a name that can be the part itself is not taken for the anchor
    assert may_place("The gear next to the big pin", "next to #3", CAT, {1: "medium gear"},
                     component="big gear")


def test_a_row_or_a_corner_is_not_a_side() -> None:
    row = "the tiny rectangle pin in the top row on the right"
    assert may_place(row, "right in top row", CAT)
    assert not may_place(row, "rightmost", CAT)
    assert not may_place(row, "top-most", CAT)
    corner = "the middle-sized rectangle pin in the lower-right corner"
    assert may_place(corner, "bottom-right corner", CAT)
    assert not may_place(corner, "rightmost", CAT)
    assert may_place("#3, in the corner", "id 3", CAT)


def test_a_clause_without_a_place_fits_any() -> None:
    assert may_place("the big square peg", "top-most", CAT)
    assert may_place("the big square peg", "2nd from left", CAT)


def test_a_listed_name_takes_its_rank() -> None:
    words = ("From top to bottom: the large circular peg, the small rectangular peg, the big "
             "rectangular peg and the tiny gear. Order: gear, small square pin.")
    assert listed_rank("the small rectangular peg", words) == ("top", 2, 4)
    assert listed_rank("the tiny gear", words) == ("top", 4, 4)
    assert listed_rank("gear", words) is None  # the order, not the listing
    assert rank_phrases("top", 2, 4) == {"2nd from top", "3rd from bottom"}
    assert "bottom-most" in rank_phrases("top", 4, 4)
    said = "the small rectangular peg"
    assert may_place(said, "2nd from top", CAT, words=words)
    assert may_place(said, "3rd from bottom", CAT, words=words)
    assert not may_place(said, "bottom-most", CAT, words=words)
    assert may_place(said, "bottom-most", CAT)  # without the words: no place to check
    assert not may_place("the tiny gear", "bottom-left corner", CAT, words=words)


def test_a_listing_with_a_typo_still_ranks() -> None:
    words = "From left to rgiht: the little round pin, the little cog and the small square pin."
    assert listed_rank("the little cog", words, CAT) == ("left", 2, 3)
    assert listed_rank("the little cog", words) is None  # no vocabulary: no repair
    assert listed_rank("the little cog", words.replace("rgiht", "top"), CAT) is None


def test_the_clauses_that_say_a_place() -> None:
    assert says_place("The one on the left: pin", CAT) and says_place("Detection 3 is a gear", CAT)
    assert not says_place("Assemble the cog first", CAT)  # "first" orders steps
    words = ("From top to bottom: the big gear, the small pin and the cog. Assemble the cog "
             "first, then the big gear. The one on the left: pin")
    assert [words[b:e] for b, e in placed_clauses(words, CAT)] == [
        "From top to bottom: the big gear", "the big gear", "the small pin", "the cog",
        "The one on the left: pin"]


def test_every_gold_place_is_what_its_clause_says() -> None:
    checked = 0
    for ex in ds.build_dataset(80, seed=11) + [ds.test_example(i, CAT) for i in range(20)]:
        parts = json.loads(ex.messages[2]["content"]).get("parts", [])
        bound = {p["detection_id"]: p["component"] for p in parts}
        words = words_in(ex.messages[1]["content"])
        for p in parts:
            checked += 1
            assert may_place(p["said"], p["where"], CAT, bound, words), p
    assert checked > 200
