"""A walk from one end by name only places the rest along that line."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

TWO_ROWS = scene((1, "big gear", 110, 140), (2, "small circular pin", 300, 120),
                 (3, "medium rectangular pin", 500, 150), (4, "small gear", 200, 360),
                 (5, "big circular pin", 430, 380))
ROW3 = scene((1, "small gear", 100, 240), (2, "medium circular pin", 320, 250),
             (3, "big gear", 540, 235))


def test_a_walk_along_a_row_from_its_end() -> None:
    text = ("top row first: the big gear far left, then the small circular pin, then the medium "
            "rectangular pin. in that order")
    assert steps(TWO_ROWS, text) == [("big gear", 1), ("small circular pin", 2),
                                     ("medium rectangular pin", 3)]


def test_a_walk_from_the_right_over_the_whole_layout() -> None:
    text = ("assemble the big gear on the far right, then the medium circular pin, "
            "then the small gear")
    assert steps(ROW3, text) == [("big gear", 3), ("medium circular pin", 2), ("small gear", 1)]


def test_a_walk_that_names_fewer_parts_than_the_line_holds_places_nothing() -> None:
    text = "assemble the big gear on the far right, then the small gear"
    assert steps(ROW3, text) is None  # the small gear could be either of the other two


def test_a_walk_across_the_row_axis_places_nothing() -> None:
    text = "top row: the big gear at the top, then the small circular pin, then the medium pin"
    assert steps(TWO_ROWS, text) is None
