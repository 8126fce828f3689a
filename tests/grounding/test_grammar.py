"""The lark grammar of selector phrases (over canonical tokens)."""

from __future__ import annotations

import pytest

from covillm.grounding.grammar import selector_at
from covillm.grounding.language import Ordinal, Remaining, RowMember, Side, Superlative


@pytest.mark.parametrize(
    ("words", "selector", "span"),
    [
        ("second one from the left is", Ordinal(2, Side.LEFT), 5),
        ("third gear from top", Ordinal(3, Side.TOP), 4),
        ("last one from the right", Ordinal(1, Side.LEFT), 5),
        ("last one on the right", Ordinal(1, Side.RIGHT), 5),
        ("second to last from the left", Ordinal(2, Side.RIGHT), 6),
        ("near last from the top", Ordinal(2, Side.BOTTOM), 5),
        ("second one at the bottom", Ordinal(2, Side.BOTTOM), 5),
        ("biggest one in the picture", Superlative(True, 1), 5),
        ("second smallest is", Superlative(False, 2), 2),
        ("remaining one", Remaining(), 2),
        ("other part is", Remaining(), 2),
    ],
)
def test_reads_the_longest_selector_phrase(words: str, selector: object, span: int) -> None:
    assert selector_at(words.split(), 0) == ((selector,), span)


@pytest.mark.parametrize("words", ["first the gear on the left", "last", "then the gear",
                                   "biggest pin"])
def test_leaves_other_words_to_the_clause_parser(words: str) -> None:
    got = selector_at(words.split(), 0)
    # "first ..." is an ordering word; a noun after a superlative stays a mention
    assert got is None or (words == "biggest pin" and got == ((Superlative(True, 1),), 1))


@pytest.mark.parametrize(
    ("words", "selectors"),
    [
        ("first one in the top row", (RowMember("row", "top"), Ordinal(1, Side.LEFT))),
        ("last one in the bottom row", (RowMember("row", "bottom"), Ordinal(1, Side.RIGHT))),
        ("second in the left column", (RowMember("column", "left"), Ordinal(2, Side.TOP))),
    ],
)
def test_ranks_within_a_line(words: str, selectors: tuple[object, ...]) -> None:
    assert selector_at(words.split(), 0) == (selectors, len(words.split()))


def test_a_rank_of_a_row_said_with_of() -> None:
    assert selector_at(["third", "part", "of", "the", "bottom", "row", "is"], 0) == (
        (RowMember("row", "bottom"), Ordinal(3, Side.LEFT)), 6)
