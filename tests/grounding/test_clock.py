"""Clock-face places around the picture's centre (covillm.grounding.clock)."""

from __future__ import annotations

from covillm.grounding import clock
from covillm.grounding.spatial import Point
from tests.grounding.grounding_helpers import scene, steps

C = (320.0, 240.0)


def test_hours_point_round_the_centre() -> None:
    up, right, down = Point(1, 320, 80, 1), Point(2, 500, 240, 1), Point(3, 330, 420, 1)
    pts = [up, right, down]
    assert clock.at_hour(pts, 12, C) == [1]
    assert clock.at_hour(pts, 3, C) == [2]
    assert clock.at_hour(pts, 6, C) == [3]
    assert clock.at_hour(pts, 9, C) == []  # nothing there
    # two parts as near an hour: both, a tie the words leave open
    tie = [Point(1, 280, 420, 1), Point(2, 360, 420, 1)]
    assert sorted(clock.at_hour(tie, 6, C)) == [1, 2]


def test_the_words_become_tokens() -> None:
    assert clock.rewrite("at three o'clock").split() == ["at", "clockthree"]
    assert clock.rewrite("about 11 oclock").split() == ["about", "clockeleven"]
    assert clock.hour_of("clockeleven") == 11 and clock.hour_of("clockwise") is None
    assert clock.as_sides("from clocktwelve") == "from top"


def test_a_request_by_the_clock() -> None:
    sc = scene((1, "big gear", 320, 90), (2, "small circular pin", 520, 250),
               (3, "medium rectangular pin", 130, 230), (4, "small gear", 330, 420))
    assert steps(sc, "The big gear is at twelve o'clock and the small gear at six o'clock. The "
                     "part at three o'clock is the small circular pin. Assemble the gears, then "
                     "the pin.") == [("big gear", 1), ("small gear", 4), ("small circular pin", 2)]
    assert steps(sc, "The part at two o'clock is the big gear. Assemble it.") is None


def test_once_the_clock_is_said_a_bare_hour_is_an_hour() -> None:
    said = clock.rewrite("from 12 o'clock: the pin at three, the gear at six.")
    assert "at clockthree" in said and "at clocksix" in said
    assert clock.rewrite("meet at three, then go") == "meet at three, then go"
