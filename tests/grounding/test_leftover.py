""""Left" meaning remaining (covillm.grounding.leftover), and a place asked, then answered."""

from __future__ import annotations

from covillm.grounding.leftover import left_as_remaining
from tests.grounding.grounding_helpers import scene, steps

SC = scene((1, "medium gear", 120, 240), (2, "big circular pin", 520, 240),
           (3, "small rectangular pin", 320, 400))


def _r(text: str) -> str:
    return " ".join(left_as_remaining(text.split(" ")))


def test_left_after_a_part_noun_or_what_is_remaining() -> None:
    assert _r("the last part left is the big gear .") == "the remaining part is the big gear ."
    assert _r("whatever is left is the big gear") == "the remaining part is the big gear"
    assert _r("the only one left , the pin") == "the remaining one , the pin"


def test_left_as_a_side_stays_a_side() -> None:
    for text in ("the one left of the gear", "the part on the left is", "the left one is",
                 "top left is the gear", "the one on the far left ."):
        assert _r(text) == text


def test_the_part_left_is_the_one_no_words_placed() -> None:
    assert steps(SC, "The leftmost part is the medium gear. The closest one to me is the small "
                     "rectangular pin. Whatever is left is the big circular pin. Assemble the big "
                     "circular pin, then the medium gear.") == [
        ("big circular pin", 2), ("medium gear", 1)]


def test_a_place_asked_then_answered() -> None:
    assert steps(SC, "the one on the far right? that's the big circular pin. the closest one to "
                     "me? that's the small rectangular pin. Assemble the small rectangular pin, "
                     "then the big circular pin.") == [
        ("small rectangular pin", 3), ("big circular pin", 2)]
