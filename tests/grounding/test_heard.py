"""Homophones a speech recognizer writes (covillm.grounding.heard), read back as meant."""

from __future__ import annotations

from covillm.grounding.heard import heard
from tests.grounding.grounding_helpers import scene, steps


def _h(text: str) -> str:
    return " ".join(heard(text.split()))


def test_words_with_no_meaning_in_the_cell_are_what_they_sound_like() -> None:
    assert _h("the pen on the write") == "the pin on the right"
    assert _h("thats the medium one") == "that is the medium one"


def test_a_preposition_is_a_number_only_where_a_number_fits() -> None:
    assert _h("number to is the pin") == "number two is the pin"
    assert _h("the to pens next to it") == "the two pins next to it"
    assert _h("with for pins around it") == "with four pins around it"
    assert _h("do three first then to") == "do three first then two"
    # prepositions stay prepositions
    assert _h("the part to the left of the gear") == "the part to the left of the gear"
    assert _h("go from left to right") == "go from left to right"
    assert _h("the pin for the gear") == "the pin for the gear"


def test_two_before_me_or_between_sides_is_to() -> None:
    assert _h("the one closest two me") == "the one closest to me"
    assert _h("gears from left two write") == "gears from left to right"
    assert _h("the two gears") == "the two gears"


def test_a_transcript_grounds_like_the_written_words() -> None:
    sc = scene((1, "medium gear", 100, 100), (2, "medium rectangular pin", 320, 120),
               (3, "small circular pin", 540, 110), (4, "big gear", 330, 380))
    assert steps(sc, "number to is the medium rectangular pin and number three is the small "
                     "circular pin do three first then to") == [
        ("small circular pin", 3), ("medium rectangular pin", 2)]


def test_their_before_a_state_is_theyre() -> None:
    assert _h("the gears their both on the table") == "the gears they are both on the table"
    assert _h("their places") == "their places"


def test_side_one_items_run_on_in_a_transcript() -> None:
    sc = scene((1, "big gear", 100, 380), (2, "medium circular pin", 220, 90),
               (3, "medium rectangular pin", 380, 100), (4, "small gear", 540, 380))
    assert steps(sc, "the to pens at the back left one medium circular pin write one medium "
                     "rectangular pin write one first") == [
        ("medium rectangular pin", 3), ("medium circular pin", 2)]
