"""Phrasings met at first contact with sets W and X (written by a third session that never saw
the grounder), each fixed as a general rule; all five were wrong plans at first contact."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

L_SHAPE = scene((1, "big gear", 100, 100), (2, "medium rectangular pin", 100, 250),
                (3, "small circular pin", 100, 400), (4, "medium gear", 260, 400),
                (5, "small gear", 420, 400))
TRIANGLE = scene((1, "medium gear", 320, 80), (2, "small rectangular pin", 150, 380),
                 (3, "small circular pin", 490, 380))
PAIR = scene((1, "small gear", 200, 240), (2, "medium circular pin", 440, 240))
ROW4 = scene((1, "medium gear", 100, 250), (2, "small rectangular pin", 240, 240),
             (3, "big circular pin", 390, 255), (4, "small gear", 540, 245))


def test_a_message_opening_with_after_goes_on_from_the_one_before() -> None:
    assert steps(L_SHAPE, "Firstly the medium gear, it is in the middle of the bottom row.",
                 "After it small gear at the most right.") == [
        ("medium gear", 4), ("small gear", 5)]
    assert steps(PAIR, "The small gear at left side, assemble it.",
                 "After it medium round pin at right side, same like before.") == [
        ("small gear", 1), ("medium circular pin", 2)]


def test_after_x_put_it_puts_the_part_named_before_after_x() -> None:
    said = "Number 3 is small round pin. After the medium gear on top put it."
    # the medium gear's place is said ("on top"): it goes first, then the pin
    assert steps(TRIANGLE, said) == [("medium gear", 1), ("small circular pin", 3)]


def test_both_with_one_part_named_asks() -> None:
    assert steps(ROW4, "the gear on the left is the medium gear",
                 "the gear on the right is the medium gear too", "assemble both") is None
    assert steps(ROW4, "the gear on the left is the medium gear",
                 "the gear on the right is the small gear", "assemble both") == [
        ("medium gear", 1), ("small gear", 4)]


COLUMN3 = scene((1, "big rectangular pin", 300, 80), (2, "big gear", 320, 230),
                (3, "medium circular pin", 310, 390))
BACK_PAIR = scene((1, "big gear", 150, 100), (2, "medium gear", 490, 100),
                  (3, "medium circular pin", 320, 400))


def test_that_in_a_later_message_is_the_part_named_before() -> None:
    assert steps(ROW4, "the one on the far left is the medium gear", "grab that first",
                 "then the small gear, it's the last one on the right", "go") == [
        ("medium gear", 1), ("small gear", 4)]


def test_an_id_then_its_name_after_a_comma() -> None:
    assert steps(BACK_PAIR, "number 1, big gear", "number 3, medium round pin", "gear first",
                 "then pin") == [("big gear", 1), ("medium circular pin", 3)]


def test_thats_all_ends_the_instruction_and_names_no_part() -> None:
    pair = scene((1, "big circular pin", 330, 120), (2, "medium gear", 310, 360))
    assert steps(pair, "top one: big round pin", "put it in", "that's all") == [
        ("big circular pin", 1)]
