"""The typed language: selectors as data, depth words as image sides, and the phrase families
the grounder reads through them (counting, superlatives, remaining, rows with their own order,
chained relations, orders by size, front/back)."""

from __future__ import annotations

import pytest

from covillm.catalog import load_catalog
from covillm.grounding.grounder import Grounder
from covillm.grounding.language import (
    ExplicitId,
    Extreme,
    Mention,
    Ordinal,
    Region,
    Relation,
    RelationKind,
    Remaining,
    RowMember,
    Side,
    Superlative,
    describe,
)
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import vocabulary_for
from tests.grounding.grounding_helpers import run, scene, steps

VOCAB = vocabulary_for(load_catalog())
GRID = scene((1, "big gear", 150, 140), (2, "small rectangular pin", 480, 130),
             (3, "medium circular pin", 170, 360), (4, "small gear", 470, 370))
LINE = scene((1, "big gear", 100, 240), (2, "small rectangular pin", 300, 250),
             (3, "medium circular pin", 500, 245))
NAMES = ("top left is the big gear, top right the small rectangular pin, bottom left the "
         "medium circular pin, bottom right the small gear. ")


def test_sides_and_phrases() -> None:
    assert Side.LEFT.opposite is Side.RIGHT and Side.TOP.axis == "v"
    assert describe(Extreme(Side.BOTTOM)) == "the lowest part"
    assert describe(Ordinal(2, Side.RIGHT)) == "2nd from the right"
    assert describe(Region("left", "top")) == "the top left"
    assert describe(Region(None, None)) == "the middle"
    assert describe(RowMember("row", "bottom")) == "the bottom row"
    assert describe(Relation(RelationKind.BETWEEN, (Mention("small", None, "gear"), 3))) == \
        "between the small gear and part 3"
    assert describe(Superlative(True, 2)) == "2nd biggest"
    assert describe(ExplicitId(4)) == "part 4" and describe(Remaining()) == "the remaining one"


def test_a_clause_becomes_typed_selectors() -> None:
    g = Grounder(load_catalog())
    (c, _), = g.clauses("the second one from the left in the bottom row is the small gear")
    assert c.locator.selectors == (RowMember("row", "bottom"), Ordinal(2, Side.LEFT))


@pytest.mark.parametrize(
    ("words", "tokens"),
    [
        ("the part at the front", ["the", "part", "at", "the", "bottom"]),
        ("the back left corner", ["the", "top", "left", "corner"]),
        ("the one closest to me", ["the", "one", "bottom"]),
        ("the one furthest away", ["the", "one", "top"]),
        ("the far left one", ["the", "left", "one"]),
        ("furthest to the right", ["to", "the", "right"]),
        ("the gear in front of the pin", ["the", "gear", "below", "the", "pin"]),
        ("the gear behind the pin", ["the", "gear", "above", "the", "pin"]),
    ],
)
def test_depth_words_are_image_sides(words: str, tokens: list[str]) -> None:
    assert tokenize(words, VOCAB) == tokens


@pytest.mark.parametrize(
    ("sc", "text", "expected"),
    [
        (LINE, "the last one from the left is the medium circular pin. the leftmost is the big "
         "gear. the remaining one is the small rectangular pin. assemble all of them from left "
         "to right", [("big gear", 1), ("small rectangular pin", 2), ("medium circular pin", 3)]),
        (LINE, "the largest part is the big gear, the rightmost is the medium circular pin and "
         "the other one is the small rectangular pin. do the gear first then the round pin "
         "then the square pin",
         [("big gear", 1), ("medium circular pin", 3), ("small rectangular pin", 2)]),
        (LINE, "the second to last from the left is the small rectangular pin. big gear "
         "leftmost, medium circular pin rightmost. assemble the square pin, then the gear, "
         "then the round pin",
         [("small rectangular pin", 2), ("big gear", 1), ("medium circular pin", 3)]),
        (GRID, "the part at the front left is the medium circular pin, the back left one is "
         "the big gear, the back right is the small rectangular pin and the front right is the "
         "small gear. assemble the big gear, the small gear, the round pin, then the square pin",
         [("big gear", 1), ("small gear", 4), ("medium circular pin", 3),
          ("small rectangular pin", 2)]),
        (GRID, "the gear behind the round pin is the big gear. the medium circular pin is front "
         "left. assemble the big gear then the round pin",
         [("big gear", 1), ("medium circular pin", 3)]),
        (GRID, NAMES + "bottom row first, right to left, then the top row, left to right",
         [("small gear", 4), ("medium circular pin", 3), ("big gear", 1),
          ("small rectangular pin", 2)]),
        (GRID, NAMES + "assemble the pins from big to small",
         [("medium circular pin", 3), ("small rectangular pin", 2)]),
        (GRID, "the big gear is top left. right of the big gear is the small rectangular pin, "
         "and the part below that pin is the small gear. the remaining one is the medium "
         "circular pin. assemble everything in that order",
         [("big gear", 1), ("small rectangular pin", 2), ("small gear", 4),
          ("medium circular pin", 3)]),
        # the rest in no stated order: as named (the cues leave their order free)
        (GRID, NAMES + "assemble the small gear first, then the rest",
         [("small gear", 4), ("big gear", 1), ("small rectangular pin", 2),
          ("medium circular pin", 3)]),
        (LINE, "the big gear is on the left, the small rectangular pin in the middle and the "
         "medium circular pin on the right. assemble the round pin, then the gear, then the "
         "other one",
         [("medium circular pin", 3), ("big gear", 1), ("small rectangular pin", 2)]),
    ],
)
def test_phrase_families(sc: object, text: str, expected: list[tuple[str, int]] | None) -> None:
    assert steps(sc, text) == expected, run(sc, text).question  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("sc", "text"),
    [
        # "the other one" while two detections are left
        (LINE, "the big gear is on the left, the medium circular pin on the right. assemble the "
         "pin first and then the other one"),
        # a row whose order inside it was never said
        (GRID, NAMES + "assemble the bottom row first, then the top row"),
        # counting past the parts there are
        (LINE, "the fifth one from the left is the big gear. assemble the big gear"),
        # the remaining one while two detections are unnamed
        (GRID, "the big gear is top left. the remaining one is the small gear. assemble the "
         "small gear"),
    ],
)
def test_asks_when_the_words_do_not_fix_it(sc: object, text: str) -> None:
    assert steps(sc, text) is None  # type: ignore[arg-type]


SQUARE = scene((1, "small gear", 150, 120), (2, "big circular pin", 480, 110),
               (3, "medium circular pin", 160, 370), (4, "big gear", 470, 360))
SQUARE_NAMES = ("the small gear is top left, the big circular pin top right, the medium circular "
                "pin bottom left and the big gear bottom right. ")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("assemble everything clockwise from the top left",
         [("small gear", 1), ("big circular pin", 2), ("big gear", 4), ("medium circular pin", 3)]),
        ("assemble everything counterclockwise from the top left",
         [("small gear", 1), ("medium circular pin", 3), ("big gear", 4), ("big circular pin", 2)]),
        ("assemble everything clockwise", None),  # where to start was never said
    ],
)
def test_orders_around_the_parts(text: str, expected: list[tuple[str, int]] | None) -> None:
    assert steps(SQUARE, SQUARE_NAMES + text) == expected


def test_a_row_listing_and_rows_in_turn() -> None:
    text = ("Front row, left to right: medium circular pin, big gear. Back row, left to right: "
            "small gear, big circular pin. Assemble the front row first, then the back row, each "
            "from left to right.")
    assert steps(SQUARE, text) == [("medium circular pin", 3), ("big gear", 4), ("small gear", 1),
                                   ("big circular pin", 2)]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("the last but one from the left is the small rectangular pin, big gear on the left, "
         "medium circular pin on the right. do the square pin then the gear then the round pin",
         [("small rectangular pin", 2), ("big gear", 1), ("medium circular pin", 3)]),
        ("the penultimate one from the right is the small rectangular pin, big gear leftmost, "
         "medium circular pin rightmost. do the square pin then the gear then the round pin",
         [("small rectangular pin", 2), ("big gear", 1), ("medium circular pin", 3)]),
        ("The part on the far right is the medium circular pin. Directly left of it is the small "
         "rectangular pin, and left of that one is the big gear. Assemble in order of size, "
         "biggest first.",
         [("big gear", 1), ("medium circular pin", 3), ("small rectangular pin", 2)]),
        # a size order without its direction is asked, not guessed
        ("The part on the far right is the medium circular pin. Directly left of it is the small "
         "rectangular pin, and left of that one is the big gear. Assemble in order of size.",
         None),
    ],
)
def test_more_counting_and_chains(text: str, expected: list[tuple[str, int]] | None) -> None:
    assert steps(LINE, text) == expected, run(LINE, text).question


def test_central_picks_the_k_parts_nearest_the_middle() -> None:
    from covillm.grounding.language import Central, describe
    from covillm.grounding.locator import Locator

    assert Locator(group=("middle", 2)).selectors == (Central(2),)
    assert describe(Central(2)) == "the 2 parts in the middle"
