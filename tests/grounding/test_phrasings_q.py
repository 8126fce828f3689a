"""Phrasings met at first contact with hand-written set Q, each fixed as a general rule (all
three were wrong plans at first contact)."""

from __future__ import annotations

from covillm.grounding.ellipsis import distribute_pairs
from tests.grounding.grounding_helpers import run, scene, steps

ROW = scene((1, "medium gear", 100, 250), (2, "small circular pin", 320, 240),
            (3, "big gear", 540, 245))
RISE = scene((1, "big circular pin", 90, 410), (2, "small gear", 250, 310),
             (3, "medium rectangular pin", 410, 210), (4, "small rectangular pin", 570, 110))


def test_a_pair_of_ids_with_names_then_please() -> None:
    said = "#3 (the big gear) and #1 (the medium gear) please, in that order."
    assert steps(ROW, said) == [("big gear", 3), ("medium gear", 1)]


def test_a_place_said_with_not_excludes_it() -> None:
    said = ("The medium gear is on the left and the big gear on the right. Assemble the gear that "
            "is not on the right.")
    assert steps(ROW, said) == [("medium gear", 1)]
    # two named gears are both not in the middle: ask
    two = ("The medium gear is on the left and the big gear on the right. Assemble the gear that "
           "is not in the middle.")
    assert not run(ROW, two).ok


def test_below_it_to_the_left_is_one_diagonal_relation() -> None:
    said = ("The medium rectangular pin is the third from the left. Assemble it, then the part "
            "just below it to the left, the small gear.")
    assert steps(RISE, said) == [("medium rectangular pin", 3), ("small gear", 2)]


def test_them_with_a_sort_means_the_parts_named() -> None:
    col = scene((1, "small gear", 320, 80), (2, "medium gear", 320, 240),
                (3, "big circular pin", 330, 400), (4, "small circular pin", 560, 250))
    said = ("The topmost part is the small gear, the part under it the medium "
            "gear, and the part under that the big circular pin. Assemble them from the bottom "
            "up.")
    assert steps(col, said) == [("big circular pin", 3), ("medium gear", 2), ("small gear", 1)]


def test_a_kind_then_only() -> None:
    said = "medium gear on the left, big gear on the right. gears only, big first."
    assert steps(ROW, said) == [("big gear", 3), ("medium gear", 1)]


def test_two_ranks_said_with_two_names_in_turn() -> None:
    toks = ["the", "first", "and", "third", "from", "the", "left", "are", "the", "big", "gear",
            "and", "the", "medium", "gear", "."]
    assert distribute_pairs(toks) == [
        "the", "first", "from", "the", "left", "is", "the", "big", "gear", ",", "the", "third",
        "from", "the", "left", "is", "the", "medium", "gear", "."]
    said = ("The first and third from the left are the medium gear and the big gear. Assemble "
            "the third, then the first.")
    assert steps(ROW, said) == [("big gear", 3), ("medium gear", 1)]
