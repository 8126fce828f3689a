"""The typo-repair cache never carries one request's plural into another's singular."""

from __future__ import annotations

from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import PluralNoun, vocabulary_for
from tests.grounding.grounding_helpers import CATALOG


def test_a_plural_said_before_leaves_a_later_singular_singular() -> None:
    vocab = vocabulary_for(CATALOG)
    said = tokenize("both pins go first", vocab)
    assert any(isinstance(t, PluralNoun) for t in said)
    later = tokenize("the pin on the left", vocab)
    assert "pin" in later and not any(isinstance(t, PluralNoun) for t in later)
    assert type(vocab.repair("pin")) is str
