"""Phrasings met at first contact with hand-written set P, each fixed as a general rule."""

from __future__ import annotations

from covillm.grounding.segment import split
from tests.grounding.grounding_helpers import scene, steps

ROW3 = scene((1, "big circular pin", 110, 240), (2, "small gear", 320, 250),
             (3, "medium rectangular pin", 530, 235))
GRID = scene((1, "medium gear", 140, 120), (2, "small rectangular pin", 490, 130),
             (3, "big gear", 150, 380), (4, "small circular pin", 480, 370))


def test_speech_without_punctuation_is_cut_into_clauses() -> None:
    toks = ["left", "one", "is", "a", "big", "gear", "right", "one", "is", "the", "small", "gear",
            "assemble", "left", "to", "right"]
    assert [c for c, _ in split(toks)] == [["left", "one", "is", "a", "big", "gear"],
                                          ["right", "one", "is", "the", "small", "gear"],
                                          ["assemble", "left", "to", "right"]]
    said = ("right one is a medium rectangular pin middle one is the small gear left one is the "
            "big circular pin assemble right to left")
    assert steps(ROW3, said) == [("medium rectangular pin", 3), ("small gear", 2),
                                 ("big circular pin", 1)]


def test_its_after_a_question() -> None:
    said = "could you do the small gear first? its in the middle. then the pin on the left"
    got = steps(ROW3, said + ", the big circular one")
    assert got == [("small gear", 2), ("big circular pin", 1)]


def test_an_end_one_first_orders_a_line() -> None:
    said = ("The top-right part is the small rectangular pin and the bottom-right part is the "
            "small circular pin. Assemble the two parts on the right, bottom one first.")
    assert steps(GRID, said) == [("small circular pin", 4), ("small rectangular pin", 2)]


def test_always_carries_a_direction_to_every_row() -> None:
    said = ("Top left: medium gear. Top right: small rectangular pin. Bottom left: big gear. "
            "Bottom right: small circular pin. Assemble the bottom row first and then the top "
            "row, always from right to left.")
    assert steps(GRID, said) == [("small circular pin", 4), ("big gear", 3),
                                 ("small rectangular pin", 2), ("medium gear", 1)]


def test_an_instructed_place_then_its_name_in_the_next_sentence() -> None:
    said = "Assemble the part in the bottom left. It's the big gear."
    assert steps(GRID, said) == [("big gear", 3)]


def test_next_to_it_on_the_right_is_right_of_it() -> None:
    said = ("The medium gear is in the top left. Next to it, on the right, is the small "
            "rectangular pin. Assemble the pin.")
    assert steps(GRID, said) == [("small rectangular pin", 2)]


PAIR = scene((1, "small gear", 150, 240), (2, "big circular pin", 480, 250))


def test_the_smaller_and_the_bigger_of_two_named_parts() -> None:
    said = ("The medium gear is top left and the small gear is bottom right. Assemble the smaller "
            "gear first, then the bigger one.")
    diag = scene((1, "medium gear", 120, 110), (2, "small circular pin", 500, 120),
                 (3, "small gear", 480, 380))
    assert steps(diag, said) == [("small gear", 3), ("medium gear", 1)]
    three = ("The medium gear is top left, the small gear bottom right and the small circular pin "
             "top right. Assemble the smaller one.")
    assert steps(diag, three) is None  # three named parts fit "one": no comparison of two


def test_is_the_larger_part_is_a_place_by_size() -> None:
    said = "The small gear is the larger part. Assemble it."
    assert steps(PAIR, said) == [("small gear", 1)]


def test_a_sort_in_a_description_is_no_instruction() -> None:
    diag = scene((1, "small gear", 120, 110), (2, "big circular pin", 500, 120),
                 (3, "medium gear", 480, 380))
    said = ("The two gears are on the diagonal from top left to bottom right: the small one top "
            "left, the medium one bottom right. Assemble the bigger of the two first, then the "
            "smaller of the two.")
    assert steps(diag, said) == [("medium gear", 3), ("small gear", 1)]
