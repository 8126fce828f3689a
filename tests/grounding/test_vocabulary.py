"""Vocabulary: synonyms, phrases, ids and typo repair."""

from __future__ import annotations

import pytest

from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import osa_distance, vocabulary_for
from tests.grounding.grounding_helpers import CATALOG

V = vocabulary_for(CATALOG)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("large cog", ["big", "gear"]),
        ("little round peg", ["small", "circular", "pin"]),
        ("tiny square pin", ["small", "rectangular", "pin"]),
        ("rectangle pin", ["rectangular", "pin"]),
        ("middle-sized gear", ["medium", "gear"]),
        ("the middle gear", ["the", "medium", "gear"]),
        ("in the middle", ["in", "the", "middle"]),
        ("20-tooth gear", ["small", "gear"]),
        ("8 mm round pin", ["small", "circular", "pin"]),
    ],
)
def test_synonyms_become_canonical_words(text: str, expected: list[str]) -> None:
    assert tokenize(text, V) == expected


def test_relations_ids_and_ordering_phrases() -> None:
    toks = tokenize("Part 3 is to the right of #2, next to number four; after that, the gear", V)
    assert toks[:4] == ["id3", "is", "rightof", "id2"]
    assert "near" in toks and "id4" in toks and "then" in toks
    assert tokenize("the upper-left one, the far right", V) == [
        "the", "top", "left", "one", ",", "the", "right"]
    assert tokenize("right next to it", V) == ["near", "it"]


@pytest.mark.parametrize(
    ("typo", "word"),
    [("gera", "gear"), ("rectangluar", "rectangular"), ("cirular", "circular"),
     ("rigth", "right"), ("smalest", "smallest"), ("assmeble", "assemble"), ("pni", "pin"),
     ("meduim", "medium"), ("lefmost", "left")],
)
def test_typos_are_repaired(typo: str, word: str) -> None:
    assert tokenize(typo, V) == [word]


@pytest.mark.parametrize("word", ["bearing", "washer", "bolt", "red", "hex", "them", "that"])
def test_real_words_are_not_repaired_into_grammar(word: str) -> None:
    assert tokenize(word, V) == [word]


def test_osa_distance_counts_a_swap_as_one_edit() -> None:
    assert osa_distance("gera", "gear") == 1
    assert osa_distance("gear", "grab") == 2
    assert osa_distance("", "pin") == 3
