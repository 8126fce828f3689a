"""Phrasings met at first contact with hand-written set O, each fixed as a general rule."""

from __future__ import annotations

from covillm.grounding.ellipsis import complete_kinds, plural_kinds
from covillm.grounding.language import Mention
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import PluralNoun, vocabulary_for
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

VOCAB = vocabulary_for(CATALOG)
ROWS = scene((1, "small gear", 100, 120), (2, "big rectangular pin", 320, 110),
             (3, "medium circular pin", 540, 125), (4, "big gear", 110, 370),
             (5, "small circular pin", 330, 360), (6, "medium gear", 530, 375))


def test_a_plural_part_noun_is_marked_and_stays_equal_to_the_singular() -> None:
    toks = tokenize("assemble the round pegs, then the cogs", VOCAB)
    assert toks == ["assemble", "the", "circular", "pin", ",", "then", "the", "gear"]
    assert [isinstance(t, PluralNoun) for t in toks if t in ("pin", "gear")] == [True, True]
    assert not any(isinstance(t, PluralNoun) for t in tokenize("the gear", VOCAB))


def test_a_plural_kind_is_a_topic_for_bare_sizes() -> None:
    toks = complete_kinds(tokenize("gears first, big then small", VOCAB))
    assert toks[-5:] == ["big", "gear", "then", "small", "gear"]


def test_plural_kinds_without_size_or_count() -> None:
    assert plural_kinds(tokenize("assemble the round pins", VOCAB)) == [
        Mention(shape="circular", noun="pin")]
    assert plural_kinds(tokenize("assemble the two gears", VOCAB)) == []
    assert plural_kinds(tokenize("assemble the small pins", VOCAB)) == []


def test_kinds_in_the_plural_then_their_members_in_turn() -> None:
    row = scene((1, "small gear", 80, 240), (2, "big rectangular pin", 240, 250),
                (3, "medium gear", 400, 245), (4, "medium circular pin", 560, 250))
    said = ("From left to right: small gear, big rectangular pin, medium gear, medium circular "
            "pin. Gears first, medium then small, then the pins from right to left.")
    assert steps(row, said) == [("medium gear", 3), ("small gear", 1), ("medium circular pin", 4),
                                ("big rectangular pin", 2)]


def test_a_plural_kind_then_the_one_of_it_that_goes_first() -> None:
    said = ("The medium circular pin is top right and the small circular pin is bottom middle. "
            "Assemble the round pins, small first.")
    assert steps(ROWS, said) == [("small circular pin", 5), ("medium circular pin", 3)]


def test_a_shape_with_one_names_a_pin() -> None:
    said = ("The part in the top right corner is the medium circular one. Assemble it.")
    assert steps(ROWS, said) == [("medium circular pin", 3)]


def test_an_instructed_place_then_its_name_after_a_semicolon() -> None:
    said = ("The big gear is bottom left. Assemble the part above the big gear; it is the small "
            "gear.")
    assert steps(ROWS, said) == [("small gear", 1)]


def test_a_row_listed_with_no_direction_reads_from_the_left() -> None:
    said = ("Top row: small gear, big rectangular pin, medium circular pin. Assemble the pin in "
            "the middle of the top row and then the gear.")
    got = run(ROWS, said)
    assert got.cues.assignments == {"small gear": 1, "big rectangular pin": 2,
                                    "medium circular pin": 3}
