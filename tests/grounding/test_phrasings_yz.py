"""The three wrong plans of sets Y and Z at first contact (written by a fourth session that
never saw the grounder), each turned into a question or the right plan by a general rule."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

GRID = scene((1, "medium gear", 150, 120), (2, "small rectangular pin", 450, 120),
             (3, "big circular pin", 150, 360), (4, "small gear", 450, 360))
L_SHAPE = scene((1, "medium rectangular pin", 100, 100), (2, "big circular pin", 100, 230),
                (3, "medium gear", 100, 360), (4, "small circular pin", 250, 360),
                (5, "big gear", 400, 360))
DIAGONAL = scene((1, "medium circular pin", 540, 70), (2, "big gear", 400, 180),
                 (3, "small gear", 260, 290), (4, "big rectangular pin", 120, 400))


def test_an_addendum_that_puts_it_before_others_is_not_dropped() -> None:
    first = ("Step 1: #3 = big circular pin.\nStep 2: #2 = small rectangular pin.\n"
             "Install #3, then #2.")
    # the gear "goes in before both pins" of an order already given: asked, never dropped
    assert steps(GRID, first,
                 "Addendum: #1 is the medium gear. It goes in before both pins.") is None


def test_numbered_steps_go_on_across_messages() -> None:
    # "Step 2" goes on from step 1 (it had replaced it and planned #1 alone); step 1's "Install
    # first" after the correction is still asked about, never dropped
    assert steps(L_SHAPE, "Step 1: #2 = medium circular pin. Install first.",
                 "Correction: #2 is the big circular pin, not medium.\nStep 2: #1, medium "
                 "rectangular pin, after it.") is None


def test_first_with_one_part_asks_what_comes_next() -> None:
    said = ("You'll notice the parts run diagonally from the back right down to the front left. "
            "Robot, the part at the back-right end is the medium circular pin, and the one at the "
            "front-left end is the big rectangular pin. Do the front one first.")
    # the first sentence describes how the parts lie; the other named part follows
    assert steps(DIAGONAL, said) == [("big rectangular pin", 4), ("medium circular pin", 1)]
    said = ("The part at the back-right end is the medium circular pin, and the one at the "
            "front-left end is the big rectangular pin. Do the front one first.")
    assert steps(DIAGONAL, said) == [("big rectangular pin", 4), ("medium circular pin", 1)]
    # one part named and instructed: "first" promises a next step the words do not give
    assert steps(DIAGONAL, "The one at the front-left end is the big rectangular pin. Do the "
                           "front one first.") is None


ROW4 = scene((1, "big gear", 120, 240), (2, "small circular pin", 260, 235),
             (3, "medium rectangular pin", 400, 245), (4, "medium gear", 530, 240))
SQUARE = scene((1, "medium gear", 150, 120), (2, "small rectangular pin", 450, 120),
               (3, "big circular pin", 150, 360), (4, "small gear", 450, 360))


def test_a_work_order_of_steps_each_with_its_part_and_its_place_in_the_order() -> None:
    said = ("Step 1: Leftmost part = big gear. Install first.\nStep 2: Rightmost part = medium "
            "gear. Install second.\nStep 3: Part directly left of the medium gear = medium "
            "rectangular pin. Install last.")
    assert steps(ROW4, said) == [("big gear", 1), ("medium gear", 4),
                                 ("medium rectangular pin", 3)]
    said = ("Step 1: Top-left = medium gear. First.\nStep 2: Bottom-right = small gear. Second.\n"
            "Step 3: Top-right = small rectangular pin. Last.")
    assert steps(SQUARE, said) == [("medium gear", 1), ("small gear", 4),
                                   ("small rectangular pin", 2)]


def test_checks_and_long_numbers_name_no_part() -> None:
    said = ("Work order 4471.\nStep 1: #4 big gear.\nStep 2: #1 medium gear.\nVerify each one "
            "seats before starting the next.")
    sq = scene((1, "medium gear", 150, 120), (2, "small rectangular pin", 450, 120),
               (3, "big circular pin", 150, 360), (4, "big gear", 450, 360))
    assert steps(sq, said) == [("big gear", 4), ("medium gear", 1)]
