"""The wrong plans of sets AI (relayed speech) and AJ (parts by their looks) at first contact,
each made right or a question by a general rule, and the newcomer's words for the parts."""

from __future__ import annotations

from covillm.grounding import spatial
from covillm.grounding.spatial import Point
from tests.grounding.grounding_helpers import scene, steps


def test_a_corner_is_outside_the_middle_third_of_both_axes() -> None:
    pts = [Point(1, 500, 400, 1), Point(2, 90, 80, 1), Point(3, 260, 170, 1),
           Point(4, 420, 240, 1), Point(5, 120, 420, 1)]
    # #4 is level with the middle of the right side: no part is in the top right corner
    assert spatial.anchored(pts, "right", "top") == []
    assert spatial.anchored(pts, "left", "top") == [2]


def test_after_them_in_a_later_message_is_the_last_step() -> None:
    sc = scene((1, "medium circular pin", 200, 200), (2, "small rectangular pin", 250, 240),
               (3, "big rectangular pin", 200, 290), (4, "medium gear", 520, 380))
    assert steps(sc, "Tell it number 3 is a big rectangular pin and number 2 is a small "
                     "rectangular pin. He wants the small one first, then the big one.",
                 "And he says the medium gear after them, the one out at the front right.") == [
        ("small rectangular pin", 2), ("big rectangular pin", 3), ("medium gear", 4)]


def test_a_newcomers_words_for_the_parts() -> None:
    sc = scene((1, "big gear", 120, 120), (2, "small circular pin", 500, 110),
               (3, "medium rectangular pin", 320, 400))
    assert steps(sc, "The big toothed wheel is top left, the little round peg top right and the "
                     "medium flat bar-shaped pin at the bottom. Wheel first, then the round peg, "
                     "then the bar.") == [
        ("big gear", 1), ("small circular pin", 2), ("medium rectangular pin", 3)]


def test_an_emails_greeting_and_bulleted_steps() -> None:
    sc = scene((1, "medium circular pin", 150, 140), (2, "small gear", 320, 130),
               (3, "big rectangular pin", 490, 150), (4, "medium gear", 170, 360),
               (5, "small circular pin", 330, 370), (6, "medium rectangular pin", 500, 350))
    # "Hi all," is no "all parts"; every bulleted item before "then" is a step
    assert steps(sc, "Hi all,\n- the small gear (back row, middle)\n- the medium gear (front row, "
                     "left)\n- then the small circular pin in the middle of the front row\n"
                     "Thanks, Ana") == [
        ("small gear", 2), ("medium gear", 4), ("small circular pin", 5)]
