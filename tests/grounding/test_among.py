"""A pick among several parts that share a name (covillm.grounding.among)."""

from __future__ import annotations

from covillm.grounding.among import split_picks
from covillm.grounding.vocabulary import PluralNoun
from tests.grounding.grounding_helpers import run, scene, steps

SC = scene((1, "small rectangular pin", 100, 240), (2, "medium gear", 550, 240),
           (3, "big circular pin", 200, 80), (4, "small gear", 320, 420),
           (5, "small gear", 520, 420))


def test_the_pick_stays_and_the_group_becomes_a_sentence_at_the_end() -> None:
    words = ["just", "the", "left", "one", "of", "the", "two", "small", PluralNoun("gear"),
             "at", "the", "bottom"]
    assert split_picks(words) == ["just", "the", "left", "small", "gear", ".", "two", "small",
                                  "gear", "at", "the", "bottom"]
    # no size, no pick: "the left one of the two gears" names no one part
    plain = ["the", "left", "one", "of", "the", "two", PluralNoun("gear")]
    assert split_picks(plain) == plain


def test_the_pick_is_read_among_the_group() -> None:
    assert steps(SC, "just the left one of the two small gears at the bottom") == [
        ("small gear", 4)]
    assert steps(SC, "the big round pin at the top first, and then the right one of the two "
                     "small gears at the bottom") == [("big circular pin", 3), ("small gear", 5)]
    # a count the group's place does not hold is asked
    assert not run(SC, "just the left one of the three small gears at the bottom").ok
