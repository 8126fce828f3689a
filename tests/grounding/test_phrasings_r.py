"""Phrasings met at first contact with hand-written set R, each fixed as a general rule (all
four were wrong plans at first contact)."""

from __future__ import annotations

from covillm.grounding.sorts import start_side_at
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import vocabulary_for
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

ZIGZAG = scene((1, "medium gear", 90, 130), (2, "big circular pin", 250, 310),
               (3, "small gear", 410, 130), (4, "small rectangular pin", 570, 310))
ROW4 = scene((1, "small gear", 90, 250), (2, "medium rectangular pin", 250, 240),
             (3, "big gear", 410, 255), (4, "medium circular pin", 570, 245))


def test_to_its_lower_right_is_a_diagonal_relation() -> None:
    assert tokenize("the part to its lower right", vocabulary_for(CATALOG))[-2:] == [
        "belowright", "it"]
    said = ("The leftmost part is the medium gear. The part to its lower right is the big "
            "circular pin. Assemble the pin.")
    assert steps(ZIGZAG, said) == [("big circular pin", 2)]


def test_a_group_then_from_a_side_is_a_sort() -> None:
    assert start_side_at(tokenize("assemble the gears from the right", vocabulary_for(CATALOG)),
                         3) == ("right", 3)
    assert start_side_at(tokenize("assemble the gear from the right", vocabulary_for(CATALOG)),
                         3) is None  # one gear: a place, not an order
    said = ("From left to right: small gear, medium rectangular pin, big gear, medium circular "
            "pin. Assemble the gears from the right.")
    assert steps(ROW4, said) == [("big gear", 3), ("small gear", 1)]


def test_its_neighbour_on_a_side_is_a_relation() -> None:
    said = ("The medium circular pin is the rightmost part and the big gear is its neighbour on "
            "the left. Assemble the gear, then the pin.")
    assert steps(ROW4, said) == [("big gear", 3), ("medium circular pin", 4)]


def test_the_part_after_it_asks() -> None:
    said = ("The big gear is the third part from the left. Assemble the big gear and the part "
            "after it.")
    assert not run(ROW4, said).ok
