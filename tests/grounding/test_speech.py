"""Spoken forms: corrections, inverted relations, references back to a relation, sorts for the
rest, the other one in an order, diagonally opposite."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

CORNERS = scene((1, "big rectangular pin", 90, 80), (2, "medium gear", 560, 90),
                (3, "small circular pin", 100, 410), (4, "big gear", 550, 400))
PAIR = scene((1, "medium rectangular pin", 200, 250), (2, "big circular pin", 440, 240))
COLUMN = scene((1, "medium circular pin", 320, 80), (2, "medium gear", 300, 240),
               (3, "small rectangular pin", 340, 400))


def test_a_correction_replaces_the_place_just_said() -> None:
    assert steps(CORNERS, "The small circular pin is top left, sorry, I mean bottom left. "
                          "Put it in.") == [("small circular pin", 3)]
    assert steps(CORNERS, "The small circular pin is top left. Put it in.") is None


def test_the_other_one_in_an_order_is_never_dropped() -> None:
    text = ("The circular pin is the big one on the right; the other one is a medium rectangular "
            "pin. Do the other one after the circular pin.")
    assert steps(PAIR, text) == [("big circular pin", 2), ("medium rectangular pin", 1)]
    text = text.replace("after", "before")
    assert steps(PAIR, text) == [("medium rectangular pin", 1), ("big circular pin", 2)]


def test_an_inverted_relation_with_a_refinement() -> None:
    text = ("Next to the big rectangular pin, on its right, is the medium gear. The big "
            "rectangular pin is top left. Medium gear, then big rectangular pin.")
    assert steps(CORNERS, text) == [("medium gear", 2), ("big rectangular pin", 1)]


def test_the_one_below_refers_to_the_part_placed_below() -> None:
    text = ("Left side: big rectangular pin on top, small circular pin below it. "
            "Start with the one below.")
    assert steps(CORNERS, text) == [("small circular pin", 3), ("big rectangular pin", 1)]


def test_first_then_a_sort_for_the_rest() -> None:
    text = ("the one in the middle is the medium gear. the one on top of it is the medium "
            "circular pin. the remaining one is the small rectangular pin. do the remaining one "
            "first, then top to bottom.")
    assert steps(COLUMN, text) == [("small rectangular pin", 3), ("medium circular pin", 1),
                                   ("medium gear", 2)]


def test_diagonally_opposite() -> None:
    text = ("The part diagonally opposite the big gear is the big rectangular pin. The big gear "
            "is bottom right. Install the pin, then the gear.")
    assert steps(CORNERS, text) == [("big rectangular pin", 1), ("big gear", 4)]
    row = scene((1, "small gear", 100, 240), (2, "big gear", 540, 235))
    assert steps(row, "The big gear is on the right. The part opposite it is the small gear. "
                      "Assemble the small gear.") is None  # a row has no diagonal


def test_a_kind_said_once_for_several_parts() -> None:
    text = ("the two gears are on the right side - medium at the back, big at the front. "
            "big one first.")
    assert steps(CORNERS, text) == [("big gear", 4), ("medium gear", 2)]


ROW = scene((1, "big circular pin", 120, 240), (2, "medium rectangular pin", 320, 230),
            (3, "big gear", 520, 250))


def test_the_right_end_is_a_place_not_the_verb_end() -> None:
    text = ("The big gear is the one on the right end, and the big circular pin is the leftmost. "
            "The other one is the medium rectangular pin. Assemble the other one.")
    assert steps(ROW, text) == [("medium rectangular pin", 2)]


def test_just_that() -> None:
    assert steps(ROW, "The gear's the big one on the right. Just that, please.") == [
        ("big gear", 3)]


def test_a_plural_kind_with_a_sort_in_the_next_clause() -> None:
    grid = scene((1, "big gear", 500, 120), (2, "medium gear", 320, 400),
                 (3, "small circular pin", 100, 200))
    assert steps(grid, "Big gear: top right. Medium gear: bottom middle. Assemble the gears, "
                       "smallest first.") == [("medium gear", 2), ("big gear", 1)]


def test_a_place_said_after_the_other_one_wins() -> None:
    four = scene((1, "big gear", 380, 300), (2, "small gear", 200, 150),
                 (3, "medium circular pin", 560, 140), (4, "small rectangular pin", 250, 420))
    text = ("The biggest one is the big gear. The small gear is the other gear, upper left. "
            "Put the small gear in, then the big one.")
    assert steps(four, text) == [("small gear", 2), ("big gear", 1)]


def test_diagonal_relations() -> None:
    four = scene((1, "big gear", 380, 300), (2, "small gear", 200, 150),
                 (3, "medium circular pin", 560, 140), (4, "small rectangular pin", 250, 420))
    text = ("The big gear is the one near the centre. The small rectangular pin is the one below "
            "and left of it. Assemble the big gear, followed by the small rectangular pin.")
    assert steps(four, text) == [("big gear", 1), ("small rectangular pin", 4)]
    text = text.replace("below and left of it", "above and to the right of it")
    assert steps(four, text.replace("small rectangular pin", "medium circular pin")) == [
        ("big gear", 1), ("medium circular pin", 3)]


def test_a_kind_sorted_inside_an_order_is_no_listing() -> None:
    three = scene((1, "medium gear", 320, 100), (2, "small rectangular pin", 150, 380),
                  (3, "medium circular pin", 500, 390))
    text = ("medium gear top, small rectangular pin bottom left, medium circular pin bottom "
            "right. all three, the pins first from left to right, then the gear")
    assert steps(three, text) == [("small rectangular pin", 2), ("medium circular pin", 3),
                                  ("medium gear", 1)]


def test_a_row_goes_on_in_the_and_clause_only() -> None:
    grid = scene((1, "big rectangular pin", 150, 120), (2, "small circular pin", 330, 110),
                 (3, "medium gear", 160, 360), (4, "small gear", 480, 370))
    text = ("the top row has the big rectangular pin on the left and the small round pin on the "
            "right. assemble the small round pin.")
    assert steps(grid, text) == [("small circular pin", 2)]
    text = ("the top row has the big rectangular pin on the left, the small gear is on the right."
            " assemble the small gear.")
    assert steps(grid, text) == [("small gear", 4)]


DIAGONAL = scene((1, "small gear", 100, 100), (2, "medium circular pin", 250, 200),
                 (3, "big gear", 400, 300), (4, "small rectangular pin", 550, 400))
TWO_ROWS = scene((1, "medium rectangular pin", 110, 110), (2, "big circular pin", 320, 100),
                 (3, "medium gear", 530, 120), (4, "small circular pin", 200, 380),
                 (5, "big rectangular pin", 450, 370))


def test_the_opposite_corner_is_opposite_the_part_just_named() -> None:
    text = ("The small gear sits in the top left corner. The small rectangular pin is in the "
            "opposite corner. Start with the pin, then the gear.")
    assert steps(DIAGONAL, text) == [("small rectangular pin", 4), ("small gear", 1)]


def test_a_row_heading_holds_for_its_sentence() -> None:
    text = ("Bottom row: small circular pin on the left, big rectangular pin on the right. "
            "Assemble the big rectangular pin.")
    assert steps(TWO_ROWS, text) == [("big rectangular pin", 5)]


def test_then_before_a_description_is_no_instruction() -> None:
    text = ("Bottom row: small circular pin on the left, big rectangular pin on the right. Then "
            "top row: the medium gear is on the right. Assemble the medium gear, then the two "
            "pins in the bottom row from left to right.")
    assert steps(TWO_ROWS, text) == [("medium gear", 3), ("small circular pin", 4),
                                     ("big rectangular pin", 5)]


def test_just_the_small_one() -> None:
    text = ("The part below and to the left of the big circular pin is the small circular pin. "
            "The big circular pin is top centre. Just the small one.")
    assert steps(TWO_ROWS, text) == [("small circular pin", 4)]  # not part 1: barely below


def test_a_listing_headed_by_its_start() -> None:
    tri = scene((1, "big gear", 320, 90), (2, "small gear", 150, 380),
                (3, "medium circular pin", 500, 390))
    text = "From the left: small gear, big gear, medium circular pin. Do them all, in that order."
    assert steps(tri, text) == [("small gear", 2), ("big gear", 1), ("medium circular pin", 3)]
    text = ("the two at the bottom: gear on the left, pin on the right. the gear is small, the "
            "pin is a medium round one. pin then gear.")
    assert steps(tri, text) == [("medium circular pin", 3), ("small gear", 2)]


def test_an_instruction_with_nothing_named_is_a_question() -> None:
    assert steps(ROW, "Assemble both parts.") is None


ROW4 = scene((1, "medium gear", 90, 250), (2, "small rectangular pin", 230, 240),
             (3, "big circular pin", 420, 260), (4, "small gear", 560, 245))
V_SHAPE = scene((1, "big rectangular pin", 100, 300), (2, "small gear", 320, 120),
                (3, "big circular pin", 540, 310))
CROSS = scene((1, "big gear", 150, 130), (2, "small circular pin", 480, 90),
              (3, "medium rectangular pin", 320, 250), (4, "medium circular pin", 130, 400),
              (5, "big rectangular pin", 500, 410))


def test_after_in_a_later_clause_orders() -> None:
    v = V_SHAPE
    text = ("Please assemble the small gear, the one highest up, after the big circular pin, the "
            "one on the far right.")
    assert steps(v, text) == [("big circular pin", 3), ("small gear", 2)]
    assert steps(v, "After the big circular pin on the far right, assemble the small gear at "
                    "the top.") == [("big circular pin", 3), ("small gear", 2)]


def test_a_group_by_kind_with_one_of_it_first() -> None:
    text = ("From left to right we have the medium gear, the small rectangular pin, the big "
            "circular pin and the small gear. Assemble the two gears, the small one first.")
    assert steps(ROW4, text) == [("small gear", 4), ("medium gear", 1)]


def test_next_to_it_on_the_left_is_left_of_it() -> None:
    text = ("The big round pin is the third from the left. Install it, then the small square pin "
            "right next to it on the left.")
    assert steps(ROW4, text) == [("big circular pin", 3), ("small rectangular pin", 2)]


def test_an_instructed_place_then_its_name() -> None:
    text = ("Start with the biggest part, it is the big gear. After that the smallest part, the "
            "small circular pin.")
    assert steps(CROSS, text) == [("big gear", 1), ("small circular pin", 2)]


def test_the_rest_sorted() -> None:
    text = ("The big gear is top left, the small circular pin top right, the medium rectangular "
            "pin in the centre. Assemble the centre one first, then the other two left to right.")
    assert steps(CROSS, text) == [("medium rectangular pin", 3), ("big gear", 1),
                                  ("small circular pin", 2)]


def test_a_place_refined_in_the_next_clause() -> None:
    v = V_SHAPE
    assert steps(v, "The small gear is at the top, in the middle. Assemble it.") == [
        ("small gear", 2)]


def test_fixes_after_set_l() -> None:
    centre = scene((1, "big gear", 320, 240), (2, "small circular pin", 120, 100),
                   (3, "small rectangular pin", 520, 110), (4, "medium circular pin", 330, 430))
    text = ("The big gear is in the centre and the three pins are around it: small round pin top "
            "left, small rectangular pin top right, medium round pin below the gear. Assemble the "
            "gear and then the pins clockwise from the top left.")
    assert steps(centre, text) == [("big gear", 1), ("small circular pin", 2),
                                   ("small rectangular pin", 3), ("medium circular pin", 4)]
    row5 = scene((1, "small gear", 70, 240), (2, "medium circular pin", 190, 250),
                 (3, "big gear", 320, 235), (4, "big rectangular pin", 450, 245),
                 (5, "medium gear", 580, 250))
    text = ("From the left: small gear, medium circular pin, big gear, big rectangular pin, "
            "medium gear. Assemble all three gears from left to right.")
    assert steps(row5, text) == [("small gear", 1), ("big gear", 3), ("medium gear", 5)]
    text = ("Assemble the medium gear, which is the rightmost, and the small gear, which is the "
            "leftmost, in reverse order.")
    assert steps(row5, text) == [("small gear", 1), ("medium gear", 5)]
    ell = scene((1, "medium rectangular pin", 120, 100), (2, "big circular pin", 120, 380),
                (3, "small gear", 480, 390))
    assert steps(ell, "The small gear is top right. Assemble it.") is None  # an empty corner
    assert steps(ell, "The small gear is bottom right. Assemble it.") == [("small gear", 3)]
    pair = scene((1, "big circular pin", 150, 250), (2, "medium gear", 480, 230))
    assert steps(pair, "The big circular pin is on the right. Assemble it.") is None  # a gear
    assert steps(pair, "The big circular pin is on the left. Assemble it.") == [
        ("big circular pin", 1)]


def test_then_with_a_relative_clause_is_still_an_instruction() -> None:
    text = ("so first take the big circular pin, the one in the bottom row on the right. then uh "
            "the big gear which is in the upper-left corner, that's it.")
    grid = scene((1, "big gear", 120, 120), (2, "small gear", 500, 110),
                 (3, "big circular pin", 500, 380), (4, "medium gear", 130, 390))
    assert steps(grid, text) == [("big circular pin", 3), ("big gear", 1)]


def test_start_with_keeps_a_counting_scope_off_the_order() -> None:
    row = scene((1, "small gear", 100, 240), (2, "big rectangular pin", 320, 250),
                (3, "medium circular pin", 540, 235))
    text = ("Counting from the left, the second one is the big square pin, the last one is the "
            "medium round pin and the first one is the small gear. Start with the big square "
            "pin, followed by the small gear.")
    assert steps(row, text) == [("big rectangular pin", 2), ("small gear", 1)]
