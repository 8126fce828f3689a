"""Phrasings of sets AE (places relative to the operator, compass and clock words) and AF
(terse radio orders), each a general rule with a layout of its own here."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

FIVE = scene((1, "big circular pin", 100, 300), (2, "medium circular pin", 250, 120),
             (3, "small circular pin", 400, 340), (4, "big gear", 540, 200),
             (5, "medium gear", 200, 430))


def test_compass_words_are_the_pictures_sides() -> None:
    assert steps(FIVE, "The part on the east edge is the big gear. Assemble it.") == [
        ("big gear", 4)]
    assert steps(FIVE, "The big circular pin is the westernmost part, the medium circular pin "
                       "the one in the north. Pin in the north first, then the west one.") == [
        ("medium circular pin", 2), ("big circular pin", 1)]


def test_two_extremes_that_pick_two_parts_ask() -> None:
    # farthest from me is #2, the west edge is #1: the words contradict each other
    assert steps(FIVE, "The big circular pin is the one farthest from me, over on the west "
                       "edge. Put it in, then the medium gear nearest me.") is None
    # a side and a half are one region
    assert steps(FIVE, "The small circular pin is on the right side, lower half. Assemble "
                       "it.") == [("small circular pin", 3)]


def test_a_place_word_not_known_is_asked_not_dropped() -> None:
    assert steps(FIVE, "The big gear is the rightmost part, on the starboard edge. Assemble "
                       "it.") is None
