"""Phrasings met at first contact with hand-written set N, each fixed as a general rule."""

from __future__ import annotations

from covillm.grounding import spatial
from covillm.grounding.order import find_sort
from covillm.grounding.spatial import Point
from tests.grounding.grounding_helpers import run, scene, steps

TRIANGLE = scene((1, "medium gear", 330, 80), (2, "big circular pin", 140, 390),
                 (3, "small rectangular pin", 510, 380))
COLUMNS = scene((1, "small gear", 110, 110), (2, "big rectangular pin", 120, 250),
                (3, "medium circular pin", 115, 390), (4, "big gear", 470, 100),
                (5, "small circular pin", 480, 240), (6, "medium gear", 490, 385))
ROW4 = scene((1, "big gear", 90, 240), (2, "small circular pin", 250, 250),
             (3, "medium rectangular pin", 410, 245), (4, "small gear", 570, 250))


def test_the_start_of_a_turn_is_the_one_said_with_it() -> None:
    text = "the pin is at the bottom right , all three clockwise starting from the top"
    assert find_sort(text) == ("clockwise:top", "clockwise from the top")
    said = ("The medium gear is at the top, the big circular pin at the bottom left, the small "
            "rectangular pin at the bottom right, all three clockwise starting from the top "
            "please.")
    assert steps(TRIANGLE, said) == [("medium gear", 1), ("small rectangular pin", 3),
                                     ("big circular pin", 2)]


def test_a_rank_and_a_step_in_one_clause() -> None:
    said = ("The fourth part from the left is the small gear. The second part from the left is "
            "the small circular pin. Assemble them, the fourth one first.")
    assert steps(ROW4, said) == [("small gear", 4), ("small circular pin", 2)]


def test_a_numbered_description_is_no_step() -> None:
    said = ("1. The small gear is the leftmost part at the top. 2. The big gear is at the top "
            "right. 3. Assemble the big gear first, then the small gear.")
    assert steps(COLUMNS, said) == [("big gear", 4), ("small gear", 1)]


def test_a_rank_from_the_top_on_one_side_counts_in_that_column() -> None:
    said = "The third part from the top on the right side is the medium gear. Assemble it."
    assert steps(COLUMNS, said) == [("medium gear", 6)]


def test_an_instructed_group_at_one_end_in_a_direction() -> None:
    said = ("Top: medium gear. Bottom left: big circular pin. Bottom right: small rectangular "
            "pin. Assemble the bottom two from left to right, then the gear.")
    assert steps(TRIANGLE, said) == [("big circular pin", 2), ("small rectangular pin", 3),
                                     ("medium gear", 1)]


def test_a_listing_around_the_layout() -> None:
    said = ("Go counterclockwise from the top: medium gear, big circular pin, small rectangular "
            "pin. Assemble the pin on the left first, then the gear.")
    assert steps(TRIANGLE, said) == [("big circular pin", 2), ("medium gear", 1)]


def test_everything_except_what_is_left_out() -> None:
    said = ("The leftmost part is the big gear and the rightmost part is the small gear. Assemble "
            "everything apart from the two in the middle, from right to left.")
    g = run(ROW4, said)
    assert g.ok and list(g.steps) == [("small gear", 4), ("big gear", 1)]
    assert g.cues.left_out == (2, 3)
    named = ("The big gear is on the far left, the small circular pin second from the left and "
             "the small gear on the far right. Assemble all but the small circular pin, left to "
             "right.")
    g = run(ROW4, named)
    assert not g.ok and "part 3" in (g.question or "")  # part 3 is in "all" and never named
    named = named.replace(" and the small gear", ", the medium rectangular pin third from the "
                          "left and the small gear")
    assert steps(ROW4, named) == [("big gear", 1), ("medium rectangular pin", 3),
                                  ("small gear", 4)]


def test_the_n_parts_nearest_an_anchor() -> None:
    pts = [Point(1, 90, 240, 1.0), Point(2, 250, 250, 1.0), Point(3, 410, 245, 1.0),
           Point(4, 570, 250, 1.0)]
    assert sorted(spatial.nearest_to_anchor(pts, None, None, 2)) == [2, 3]
    assert spatial.nearest_to_anchor(pts, None, None, 1) == []  # 2 and 3 are level
    assert spatial.nearest_to_anchor(pts, "left", None, 1) == [1]
