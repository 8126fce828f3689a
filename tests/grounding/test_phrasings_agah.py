"""The five wrong plans of sets AG (a tired typist) and AH (places through other parts) at
first contact, each made right or a question by a general rule (own layouts here)."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

DIAG = scene((1, "medium gear", 100, 80), (2, "small rectangular pin", 230, 180),
             (3, "medium circular pin", 360, 270), (4, "big gear", 500, 380))


def test_in_that_order_but_backwards_reverses_a_listing() -> None:
    assert steps(DIAG, "diagonal from top left to bottom right: medium gear, small rect pin, "
                       "medium circular pin, big gear. do it in that order but backwards") == [
        ("big gear", 4), ("medium circular pin", 3), ("small rectangular pin", 2),
        ("medium gear", 1)]
    # "from the front backwards" is a direction, not a reversal
    col = scene((1, "small rectangular pin", 500, 70), (2, "medium gear", 510, 180),
                (3, "big rectangular pin", 495, 290))
    assert steps(col, "Top to bottom: small rectangular pin, medium gear, big rectangular pin. "
                      "Assemble from the front backwards.") == [
        ("big rectangular pin", 3), ("medium gear", 2), ("small rectangular pin", 1)]


def test_it_after_several_parts_names_none_of_them() -> None:
    assert steps(DIAG, "medium gear top left, big gear bottom right. do it like the sheet "
                       "says") is None
    # one part named just before: "it" is that part
    assert steps(DIAG, "the medium gear is top left. do it") == [("medium gear", 1)]


def test_a_part_after_all_the_others() -> None:
    row = scene((1, "big circular pin", 100, 380), (2, "small gear", 250, 390),
                (3, "medium rectangular pin", 400, 370), (4, "small circular pin", 400, 150))
    assert steps(row, "Place all four. The bottom row left to right first: big circular pin, "
                      "small gear, medium rectangular pin. The small circular pin above the "
                      "medium rectangular pin goes after all of them.") == [
        ("big circular pin", 1), ("small gear", 2), ("medium rectangular pin", 3),
        ("small circular pin", 4)]
    # said in a later message it goes on from the order before, where a part of that order was
    # never placed: asked, not planned without it
    assert steps(row, "Count the bottom row from the left: the first is the big circular pin, "
                      "the third is the medium gear. Place the third before the first.",
                 "The small circular pin at the top goes after both.") is None


def test_a_later_claim_on_a_named_part_is_asked_unless_it_corrects() -> None:
    sc = scene((1, "medium circular pin", 80, 200), (2, "big gear", 250, 100),
               (3, "small gear", 400, 300), (4, "big rectangular pin", 580, 180))
    assert steps(sc, "Part 4 is the big rectangular pin on the far right.",
                 "Now place the small gear, the rightmost part.") is None
    assert steps(sc, "Part 4 is the small gear.",
                 "Sorry, part 4 is the big rectangular pin. Place it.") == [
        ("big rectangular pin", 4)]


def test_yes_but_corrects_a_suggested_part() -> None:
    sc = scene((1, "small gear", 100, 200), (2, "big rectangular pin", 400, 200))
    assert steps(sc, "#2 is the big circular pin.", "yes, but #2 is the big rectangular pin. "
                 "Assemble the small gear, #1, then the big rectangular pin.") == [
        ("small gear", 1), ("big rectangular pin", 2)]
