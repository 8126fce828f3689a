"""Spoken disfluencies (covillm.grounding.disfluency): fillers, repairs, restarts, stutters."""

from __future__ import annotations

from covillm.grounding.disfluency import fluent
from tests.grounding.grounding_helpers import scene, steps


def _f(text: str) -> str:
    return " ".join(fluent(text.split(" ")))


def test_fillers_carry_nothing() -> None:
    assert _f("then , uh , the gear") == "then , the gear"
    assert _f("the medium one i think , and") == "the medium one , and"


def test_a_parallel_repair_replaces_what_it_repairs() -> None:
    assert _f("the left gear , no , sorry , the right gear , the medium gear") == (
        "the right gear , the medium gear")
    assert _f("and the third , no , the bottom one") == "and the bottom one"
    # a correction that keeps the part's name is the clause reader's, not a repair
    text = "the small circular pin is top left , sorry , i mean bottom left"
    assert _f(text) == text


def test_restarts_and_stutters() -> None:
    assert _f("then the gear that is , the left gear") == "then the left gear"
    assert _f("that is a medium , medium rectangular pin , medium rectangular pin") == (
        "that is a medium rectangular pin")
    # a list is not a stutter
    assert _f("small gear , medium gear , big gear") == "small gear , medium gear , big gear"


LINE = scene((1, "big circular pin", 80, 100), (2, "medium gear", 90, 240),
             (3, "small rectangular pin", 85, 380), (4, "big rectangular pin", 330, 200))


def test_a_trainee_correcting_themselves_is_understood() -> None:
    text = ("the column on the left, um, counting from the top, the second one is the medium "
            "gear, and the third, no, the bottom one, is the small rectangular pin. the "
            "rectangular pin first, then the gear.")
    assert steps(LINE, text) == [("small rectangular pin", 3), ("medium gear", 2)]


def test_a_tag_question_holds_no_side() -> None:
    assert _f("so 2 then 4 , right ?") == "so 2 then 4 ?"
    assert _f("the gear first . right ?") == "the gear first . ?"
    assert _f("is it correct ?") == "is it correct ?"  # not after a pause: no tag
    assert _f("the one on the right ?") == "the one on the right ?"  # a side, asked about


def test_a_trailing_right_is_no_rightmost_part() -> None:
    sc = scene((1, "big gear", 120, 200), (2, "medium circular pin", 260, 320),
               (3, "small gear", 400, 180), (4, "big rectangular pin", 540, 340))
    assert steps(sc, "The medium circular pin is part 2 and the big gear is part 1. "
                     "Pin first, then the gear, right?") == [
        ("medium circular pin", 2), ("big gear", 1)]
