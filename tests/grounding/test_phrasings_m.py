"""Phrasings met at first contact with hand-written set M, each fixed as a general rule."""

from __future__ import annotations

from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import vocabulary_for
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

DIAGONAL = scene((1, "big gear", 90, 70), (2, "small circular pin", 300, 230),
                 (3, "medium rectangular pin", 560, 420))
GRID = scene((1, "medium gear", 120, 110), (2, "small rectangular pin", 510, 120),
             (3, "big circular pin", 130, 380), (4, "small gear", 500, 370))
TWO_ROWS = scene((1, "small circular pin", 110, 120), (2, "big gear", 320, 110),
                 (3, "medium gear", 530, 125), (4, "big rectangular pin", 110, 360),
                 (5, "small gear", 330, 370), (6, "medium circular pin", 530, 355))
ROW_AND_ONE = scene((1, "medium gear", 150, 260), (2, "big circular pin", 330, 250),
                    (3, "small gear", 480, 260), (4, "medium rectangular pin", 330, 70))


def test_a_sort_along_a_diagonal() -> None:
    said = ("On a diagonal from the top left to the bottom right: big gear, small circular pin, "
            "medium rectangular pin. Assemble them from the bottom right up.")
    assert steps(DIAGONAL, said) == [("medium rectangular pin", 3), ("small circular pin", 2),
                                     ("big gear", 1)]
    listed = ("From top left to bottom right they are the big gear, the small circular pin and "
              "the medium rectangular pin. Assemble all of them in that order.")
    assert steps(DIAGONAL, listed) == [("big gear", 1), ("small circular pin", 2),
                                       ("medium rectangular pin", 3)]


def test_a_place_then_which_is_its_name() -> None:
    said = ("Begin with the part to the right of the medium gear, which is the small rectangular "
            "pin. The medium gear is top left. Do the medium gear afterwards.")
    assert steps(GRID, said) == [("small rectangular pin", 2), ("medium gear", 1)]


def test_a_heading_with_everything_is_no_instruction() -> None:
    said = ("Everything on the left: the medium gear at the top and the big circular pin below "
            "it. Pin first.")
    assert steps(GRID, said) == [("big circular pin", 3), ("medium gear", 1)]


def test_its_without_apostrophe_names_the_part_just_placed() -> None:
    assert tokenize("its the big one", vocabulary_for(CATALOG))[:2] == ["it", "is"]
    assert tokenize("the pin on its left", vocabulary_for(CATALOG))[-1] == "it"  # possessive
    said = "the gear is at the bottom right. its the small one. only that one please"
    assert steps(GRID, said) == [("small gear", 4)]


def test_a_rank_said_before_is_what_the_nth_one_refers_to() -> None:
    said = ("The first part of the bottom row is the big rectangular pin; the second part of the "
            "bottom row is the small gear. Assemble the second one, then the first one.")
    assert steps(TWO_ROWS, said) == [("small gear", 5), ("big rectangular pin", 4)]


def test_level_parts_at_an_end_and_only_one_named() -> None:
    said = ("top middle is the big gear, bottom middle is the small gear. do the top one first "
            "and then the bottom one.")
    assert steps(TWO_ROWS, said) == [("big gear", 2), ("small gear", 5)]


def test_the_other_of_a_kind_in_an_instruction() -> None:
    said = ("The part nearest the top-left corner is the medium gear and the one nearest the "
            "bottom-right corner is the small gear. Assemble the gear nearest the bottom-right "
            "corner first and the other gear after that.")
    assert steps(GRID, said) == [("small gear", 4), ("medium gear", 1)]


def test_a_group_whose_members_then_get_their_own_places_in_the_order() -> None:
    said = ("The gear in the middle of the top row is big, the gear at the top right is medium "
            "and the one at the bottom middle is small. Assemble all the gears, small first, "
            "then the big one, then the medium one.")
    assert steps(TWO_ROWS, said.replace("small first", "the small one first")) == [
        ("small gear", 5), ("big gear", 2), ("medium gear", 3)]


def test_a_kind_then_the_one_of_it_that_goes_first() -> None:
    said = ("The small circular pin is at the top left and the medium circular pin at the bottom "
            "right. Assemble the pins, the medium one first.")
    assert steps(TWO_ROWS, said) == [("medium circular pin", 6), ("small circular pin", 1)]


def test_that_alone_as_the_anchor_of_a_relation() -> None:
    said = ("The lowest part on the left is the big circular pin, and the part above that is the "
            "medium gear. Assemble the gear.")
    assert steps(GRID, said) == [("medium gear", 1)]


def test_middle_before_a_noun_is_a_place_when_a_size_follows() -> None:
    said = "The middle pin is the big circular pin. Assemble it."
    assert steps(ROW_AND_ONE, said) == [("big circular pin", 2)]
    # without a size of its own, "the middle gear" is the medium gear
    toks = tokenize("assemble the middle gear", vocabulary_for(CATALOG))
    assert "medium" in toks


def test_the_kinds_in_the_plural_need_more_than_one_named() -> None:
    said = "The gear on the right is small. Assemble the gears."
    g = run(ROW_AND_ONE, said)
    assert not g.ok and "other gears" in (g.question or "")
    two = ("The gear on the right is small and the gear on the left is medium. Assemble the "
           "gears from left to right.")
    assert steps(ROW_AND_ONE, two) == [("medium gear", 1), ("small gear", 3)]
