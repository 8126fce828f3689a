"""Readings from the AM/AN round (an everyday operator; a first-day user): each a general rule."""

from __future__ import annotations

from covillm.grounding.ellipsis import it_in_order
from tests.grounding.grounding_helpers import run, scene, steps

CORNERS = scene((1, "medium gear", 70, 60), (2, "small rectangular pin", 580, 70),
                (3, "big rectangular pin", 75, 420), (4, "big gear", 570, 410),
                (5, "medium circular pin", 320, 240))
FRONT = scene((1, "small gear", 200, 300), (2, "medium gear", 440, 300),
              (3, "medium rectangular pin", 320, 110))
LAYOUT = ("The two gears are at the front. The left one is a small gear, the right one is a "
          "medium gear.")


def test_the_middle_of_a_side_holds_only_parts_in_that_sides_third() -> None:
    # part 5 lies in the centre, not at the middle of the bottom edge (nothing is there)
    assert steps(CORNERS, "Assemble the small rectangular pin in the top right, then the medium "
                          "circular pin in the middle of the bottom edge.") is None
    assert steps(CORNERS, "Assemble the small rectangular pin in the top right, then the medium "
                          "circular pin in the centre.") == [
        ("small rectangular pin", 2), ("medium circular pin", 5)]


def test_an_order_said_to_matter_and_not_given_is_asked() -> None:
    g = run(CORNERS, "The top right part is the small rectangular pin and the bottom right one "
                     "the big gear. Assemble the big gear and the small rectangular pin. The "
                     "order matters, so be careful.")
    assert not g.ok and "order matters" in (g.question or "")
    assert steps(CORNERS, "The top right part is the small rectangular pin and the bottom right "
                          "one the big gear. The order matters: the big gear first, then the "
                          "small rectangular pin.") == [
        ("big gear", 4), ("small rectangular pin", 2)]


def test_it_before_or_after_a_part_is_the_part_just_named() -> None:
    said = "the pin is a medium rectangular pin . do it after the medium gear"
    meant = ("the pin is a medium rectangular pin . do the medium rectangular pin after the "
             "medium gear")
    assert it_in_order(said.split(" ")) == meant.split(" ")
    assert steps(FRONT, LAYOUT, "Assemble the medium gear first, then the small gear.",
                 "Oh, and the pin at the back is a medium rectangular pin. Do it after the medium "
                 "gear and before the small gear.") == [
        ("medium gear", 2), ("medium rectangular pin", 3), ("small gear", 1)]


def test_a_later_order_that_drops_a_part_is_asked() -> None:
    g = run(FRONT, LAYOUT, "Assemble the medium gear first, then the small gear.",
            "The pin at the back is a medium rectangular pin. Put it after the medium gear.")
    assert not g.ok and "small gear" in (g.question or "")
    assert steps(FRONT, LAYOUT, "Assemble the medium gear first, then the small gear.",
                 "Actually, just the small gear.") == [("small gear", 1)]


ROWS = scene((1, "big rectangular pin", 200, 150), (2, "medium rectangular pin", 440, 150),
             (3, "big gear", 200, 330), (4, "medium gear", 440, 330))


def test_first_before_a_sort_is_a_step_not_a_rank() -> None:
    # "bottom row first left to right": the bottom row comes first, walked left to right
    assert steps(ROWS, "Top: big rect pin left, medium rect pin right. Bottom: big gear left, "
                       "medium gear right. Everything please, bottom row first left to right, "
                       "then top row left to right.") == [
        ("big gear", 3), ("medium gear", 4), ("big rectangular pin", 1),
        ("medium rectangular pin", 2)]


def test_then_an_id_which_is_a_part_is_a_step() -> None:
    assert steps(ROWS, "Put id 4 in - medium gear. Then id 2 which is the medium rectangular "
                       "pin.") == [("medium gear", 4), ("medium rectangular pin", 2)]


BACK = scene((1, "medium circular pin", 150, 140), (2, "small gear", 320, 130),
             (3, "big rectangular pin", 490, 150), (4, "medium gear", 170, 360),
             (5, "small circular pin", 330, 370), (6, "medium rectangular pin", 500, 350))


def test_a_listing_asked_for_before_its_names_is_the_order() -> None:
    for said in ("back row, left to right please: medium circular pin, small gear, big "
                 "rectangular pin.",
                 "Assemble the back row from left to right: medium circular pin, small gear, "
                 "big rectangular pin."):
        assert steps(BACK, said) == [("medium circular pin", 1), ("small gear", 2),
                                     ("big rectangular pin", 3)], said
    # a listing with no request in it still only describes
    assert steps(BACK, "Back row, left to right: medium circular pin, small gear, big "
                       "rectangular pin.") is None


def test_counting_down_or_over_all_parts_from_a_side() -> None:
    spread = scene((1, "big gear", 100, 300), (2, "small circular pin", 220, 120),
                   (3, "medium gear", 340, 330), (4, "small rectangular pin", 460, 180))
    assert steps(spread, "Counting all parts from left to right, the third one is a medium gear "
                         "and the fourth one is a small rectangular pin. Assemble the fourth, "
                         "then the third.") == [("small rectangular pin", 4), ("medium gear", 3)]
    assert steps(spread, "Counting down from the top, the second part is the small rectangular "
                         "pin. Assemble it.") == [("small rectangular pin", 4)]


TWO_ROWS = scene((1, "small gear", 150, 120), (2, "small rectangular pin", 450, 130),
                 (3, "big rectangular pin", 160, 360), (4, "medium rectangular pin", 440, 350))


def test_each_row_its_own_listing_in_turn() -> None:
    assert steps(TWO_ROWS, "Top row first, right to left: the small rectangular pin and the "
                           "small gear. then the bottom row, left to right: the big rectangular "
                           "pin and the medium rectangular pin.") == [
        ("small rectangular pin", 2), ("small gear", 1), ("big rectangular pin", 3),
        ("medium rectangular pin", 4)]


def test_then_a_row_and_its_part_is_a_step() -> None:
    col = scene((1, "medium gear", 300, 80), (2, "medium rectangular pin", 310, 240),
                (3, "small circular pin", 290, 400))
    assert steps(col, "Top row first: the medium gear. then the middle row: the medium "
                      "rectangular pin. then the bottom row: the small circular pin.") == [
        ("medium gear", 1), ("medium rectangular pin", 2), ("small circular pin", 3)]


COLUMN = scene((1, "small circular pin", 480, 60), (2, "big circular pin", 470, 180),
               (3, "medium rectangular pin", 490, 300), (4, "big gear", 150, 250),
               (5, "small gear", 160, 420))


def test_a_line_introduced_by_its_side_scopes_what_follows() -> None:
    assert steps(COLUMN, "On the right there's a column of three pins. The middle one is a big "
                         "circular pin.", "The bottom one of that column is a medium rectangular "
                         "pin.", "Put together the medium rectangular pin and then the big "
                         "circular pin.", "Oh, and finish with the big gear, that's number 4.") == [
        ("medium rectangular pin", 3), ("big circular pin", 2), ("big gear", 4)]


CENTRE = scene((1, "small circular pin", 80, 420), (2, "big gear", 200, 120),
               (3, "medium rectangular pin", 360, 260), (4, "small circular pin", 520, 80))


def test_the_part_closest_to_the_centre_is_the_part_in_the_centre() -> None:
    assert steps(CENTRE, "The part closest to the centre of the picture is a medium rectangular "
                         "pin. Put it in after the big gear, which is the largest part, up at "
                         "the top left.") == [("big gear", 2), ("medium rectangular pin", 3)]


def test_it_placed_against_a_part_and_never_named_is_asked() -> None:
    g = run(CENTRE, "Put it in right after the big gear, which is part 2.")
    assert not g.ok and "'it'" in (g.question or "")


ROW4 = scene((1, "big gear", 100, 300), (2, "small circular pin", 250, 280),
             (3, "medium rectangular pin", 400, 320), (4, "small gear", 540, 260))


def test_an_id_in_brackets_after_a_placed_part_is_its_id() -> None:
    assert steps(ROW4, "please assemble the big gear on the left (#1), then the small gear on "
                       "the far right") == [("big gear", 1), ("small gear", 4)]
    # and must agree with the place said
    assert steps(ROW4, "please assemble the big gear on the left (#4), then the small gear on "
                       "the far right") is None


def test_a_follow_up_placed_after_those_goes_last() -> None:
    corners = scene((1, "big rectangular pin", 60, 50), (2, "small gear", 590, 60),
                    (3, "medium circular pin", 70, 430), (4, "big gear", 580, 420),
                    (5, "small rectangular pin", 330, 250))
    assert steps(corners, "big gear bottom right then the small gear top right",
                 "oh and the medium round pin bottom left after those") == [
        ("big gear", 4), ("small gear", 2), ("medium circular pin", 3)]


def test_quantifiers_in_a_describing_sentence_say_nothing_of_the_order() -> None:
    row = scene((1, "big rectangular pin", 80, 260), (2, "small rectangular pin", 200, 300),
                (3, "medium rectangular pin", 320, 250), (4, "small circular pin", 440, 290),
                (5, "big circular pin", 560, 250))
    assert steps(row, "The medium rectangular pin is the middle part of the row, and the big "
                      "circular pin is at the right end of the row. The small circular pin is the "
                      "part between those two. Assemble the big circular pin, then the small "
                      "circular pin.") == [("big circular pin", 5), ("small circular pin", 4)]


def test_its_in_two_joined_clauses_is_one_part() -> None:
    front = scene((1, "small gear", 120, 130), (2, "big rectangular pin", 300, 140),
                  (3, "medium gear", 480, 130), (4, "small rectangular pin", 130, 350),
                  (5, "big gear", 310, 360), (6, "medium rectangular pin", 490, 350))
    assert steps(front, "The big gear is in the middle of the front row. The small rectangular "
                        "pin is to its left, and the medium rectangular pin is to its right. "
                        "Please assemble the small rectangular pin, then the big gear, then the "
                        "medium rectangular pin.") == [
        ("small rectangular pin", 4), ("big gear", 5), ("medium rectangular pin", 6)]


TRIO = scene((1, "big gear", 320, 120), (2, "medium circular pin", 200, 360),
             (3, "small rectangular pin", 440, 350))


def test_a_digit_after_a_name_is_its_label() -> None:
    assert steps(TRIO, "small rectangular pin at 3 and then the medium round pin 2") == [
        ("small rectangular pin", 3), ("medium circular pin", 2)]
    assert steps(TRIO, "the gear at 3 o'clock first") is None  # an hour, no label


def test_an_id_outside_the_parts_its_place_fits_is_asked() -> None:
    # part 1 is at the back; "down at the front" fits parts 2 and 3 (level), never part 1
    assert steps(TRIO, "big gear is 1 down at the front, take it first, then the medium round "
                       "pin 2 and the small rectangular pin 3") is None


def test_a_counted_kind_heads_names_that_carry_ids() -> None:
    four = scene((1, "big circular pin", 180, 120), (2, "small gear", 190, 350),
                 (3, "medium rectangular pin", 450, 130), (4, "big gear", 460, 340))
    assert steps(four, "both gears, bigger first, big gear front right at 4 then small gear "
                       "front left at 2") == [("big gear", 4), ("small gear", 2)]
    # without ids the head would scope the places after it, which is not read: asked
    assert steps(four, "the two gears, the right one is the big gear and the left one the small "
                       "gear. big gear first, then the small gear.") is None
