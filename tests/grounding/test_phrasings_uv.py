"""Phrasings met at first contact with sets U and V (written by a second session that never saw
the grounder), each fixed as a general rule; the first three were wrong plans at first contact."""

from __future__ import annotations

from covillm.grounding import spatial
from covillm.grounding.spatial import Point
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import vocabulary_for
from tests.grounding.grounding_helpers import CATALOG, scene, steps

SCATTER6 = scene((1, "big gear", 90, 120), (2, "small gear", 300, 70),
                 (3, "medium rectangular pin", 520, 150), (4, "small circular pin", 200, 300),
                 (5, "big rectangular pin", 420, 330), (6, "medium gear", 560, 410))
STACKED = scene((1, "big gear", 300, 150), (2, "small gear", 320, 350))
FOUR = scene((1, "medium gear", 120, 200), (2, "small gear", 500, 220),
             (3, "medium circular pin", 220, 380), (4, "small circular pin", 420, 390))


def test_the_centre_of_the_picture_is_the_images_centre() -> None:
    # the parts' mean picks #5; the picture's centre (320, 240) is as near #4 as #5
    assert steps(SCATTER6, "part in the center of the pic = big rect pin, do it") is None
    assert steps(SCATTER6, "the part in the middle = big rect pin, do it") == [
        ("big rectangular pin", 5)]
    row = scene((1, "small gear", 100, 240), (2, "big gear", 320, 240),
                (3, "medium gear", 540, 240))
    assert steps(row, "The middle one is the big gear. Assemble it.") == [("big gear", 2)]


def test_an_extreme_must_lead_clearly_for_its_offset_across() -> None:
    pts = [Point(1, 300, 150, 1.0), Point(2, 320, 350, 1.0)]
    assert spatial.extreme(pts, "left") == [1, 2]  # one above the other: no left one
    assert spatial.extreme([Point(1, 100, 240, 1.0), Point(2, 250, 260, 1.0)], "left") == [1]
    said = ("The gear on the left is the big gear and the gear on the right is the small one. "
            "Please do the big gear first, then the small one.")
    assert steps(STACKED, said) is None


def test_before_it_against_an_order_that_says_the_other_is_asked() -> None:
    first = ("The medium gear is on the left and the small gear is on the right. Do the medium "
             "gear first, then the small one.")
    assert steps(FOUR, first) == [("medium gear", 1), ("small gear", 2)]
    assert steps(FOUR, first, "Actually the small gear has to go in first, and the medium gear "
                 "still has to come before it.") is None
    assert steps(FOUR, first, "Actually the small gear goes in first, and the medium gear comes "
                 "after it.") == [("small gear", 2), ("medium gear", 1)]


COLUMN4 = scene((1, "small gear", 320, 70), (2, "medium rectangular pin", 330, 180),
                (3, "big gear", 315, 290), (4, "small circular pin", 325, 400))
CROSS = scene((1, "big gear", 320, 240), (2, "small circular pin", 320, 120),
              (3, "medium circular pin", 450, 250), (4, "small rectangular pin", 200, 300))


def test_nearest_to_where_i_am_standing_is_the_front() -> None:
    said = ("The part nearest to where I'm standing is the small round pin, and the one just "
            "behind it is the big gear. Put the gear in first and then the pin.")
    assert steps(COLUMN4, said) == [("big gear", 3), ("small circular pin", 4)]


def test_common_words_are_not_repaired_into_grammar_words() -> None:
    said = ("Second from the back is the medium rectangular pin. Second from the front is the big "
            "gear. I want the pin done before the gear, if you don't mind.")
    assert steps(COLUMN4, said) == [("medium rectangular pin", 2), ("big gear", 3)]


def test_two_places_for_one_part_meet_where_both_fit() -> None:
    said = ("The part closest to the big gear is the small round pin; it's the one sitting just "
            "above the gear in the picture. Put that pin in first, and then the gear itself, "
            "which is the large part in the centre.")
    assert steps(CROSS, said) == [("small circular pin", 2), ("big gear", 1)]


def test_an_aside_that_names_the_part_again_gives_its_place() -> None:
    four = scene((1, "medium gear", 120, 200), (2, "small gear", 500, 220),
                 (3, "medium circular pin", 220, 380), (4, "small circular pin", 420, 390))
    said = ("The pin closest to the small gear is the small circular pin. Please do the small "
            "gear (it's the gear on the right) first, and then that pin.")
    assert steps(four, said) == [("small gear", 2), ("small circular pin", 4)]


TRIO_AND_ONE = scene((1, "big gear", 150, 150), (2, "medium rectangular pin", 270, 110),
                     (3, "big circular pin", 200, 260), (4, "small gear", 540, 400))


def test_a_group_clustered_together_scopes_and_one_not_understood_asks() -> None:
    said = ("Of the three parts clustered together, the one furthest to the back is the medium "
            "rectangular pin, and the one closest to me is the big circular pin. Do the round pin "
            "first and the rectangular one after it.")
    assert steps(TRIO_AND_ONE, said) == [("big circular pin", 3), ("medium rectangular pin", 2)]
    # a group the grounder cannot place: the places after it are not read over the whole layout
    said = ("Of the three parts I put down earlier, the one closest to me is the big circular pin. "
            "Assemble it.")
    assert steps(TRIO_AND_ONE, said) is None


def test_right_in_the_middle_is_no_side() -> None:
    row = scene((1, "medium circular pin", 80, 100), (2, "big gear", 200, 110),
                (3, "small rectangular pin", 320, 95), (4, "medium gear", 440, 105),
                (5, "big circular pin", 560, 100))
    said = ("The part right in the middle of that back row is the small rectangular pin, and the "
            "one on the very far right end is the large circular pin. I'd like you to start with "
            "the large circular pin and then do the small rectangular one.")
    assert steps(row, said) == [("big circular pin", 5), ("small rectangular pin", 3)]


GRID6 = scene((1, "big gear", 150, 140), (2, "medium gear", 320, 140),
              (3, "small gear", 490, 140), (4, "big rectangular pin", 150, 340),
              (5, "medium rectangular pin", 320, 340), (6, "small rectangular pin", 490, 340))


def test_a_side_said_alone_then_a_place_across_it_is_that_sides_line() -> None:
    assert "above" not in tokenize("over on the right-hand side", vocabulary_for(CATALOG))
    said = ("The middle column has the medium gear at the back and the medium rectangular pin at "
            "the front. Over on the right-hand side, the small gear is the one at the back. "
            "Please do the medium gear, then the small gear.")
    assert steps(GRID6, said) == [("medium gear", 2), ("small gear", 3)]
