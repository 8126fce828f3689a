"""Splitting the operator's words into clauses."""

from __future__ import annotations

from covillm.grounding.clauses import CLAUSE_BREAK, clauses


def _texts(words: str) -> list[str]:
    return [words[b:e] for b, e in clauses(words)]


def test_clauses_end_at_punctuation_and_sequence_words() -> None:
    words = "The leftmost one is the big gear. Assemble it first, then the pin -> the cog; done"
    assert _texts(words) == ["The leftmost one is the big gear", "Assemble it first", "the pin",
                             "the cog", "done"]
    assert _texts("1. round pin\n2. tiny gear.") == ["1", "round pin", "2", "tiny gear"]
    assert _texts("Start with the gear followed by the pin, finally the cog") == [
        "Start with the gear", "the pin", "the cog"]


def test_a_decimal_point_does_not_end_a_clause() -> None:
    assert _texts("the 2.5 cm gear is left") == ["the 2.5 cm gear is left"]
    assert not CLAUSE_BREAK.search("The one at the bottom: big square pin")
    assert not CLAUSE_BREAK.search("the one next to the pin")  # "next to" is a place
