"""What a part's name in the operator's words can denote.

A *name* is a noun of the catalog (``gear``, ``pin``; ``one`` after a size or shape word) with the
size and shape words right before it, read from the vocabulary's canonical tokens (synonyms and
typo repair included, :func:`covillm.grounding.tokens.tokenize`). It denotes every catalog
part whose size, shape and noun agree with the words it has::

    denotes(size?, shape?, noun) = {p ∈ catalog : noun(p) = noun ∧ (size = ∅ ∨ size(p) = size)
                                                  ∧ (shape = ∅ ∨ shape(p) = shape)}

so "little rund peg" denotes {small circular pin}, "cog" the three gears and "the big one" every
big part. A shape word is ignored for gears, as the catalog's names are. This is how a planner's
trace is held to its own quotes: a step quoted as "rectangular pin" cannot be a gear.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache

from covillm.catalog import Catalog
from covillm.grounding.clauses import Spans, clauses
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import Vocabulary, vocabulary_for


def _denotes(catalog: Catalog, size: str | None, shape: str | None, noun: str | None
             ) -> frozenset[str]:
    out = set()
    for part in catalog.parts:
        kind = part.category.split()
        if noun is not None and kind[-1] != noun:
            continue
        if size is not None and part.size != size:
            continue
        if shape is not None and kind[-1] != "gear" and shape not in kind[:-1]:
            continue
        out.add(part.name)
    return frozenset(out)


def names_in(tokens: Sequence[str], vocab: Vocabulary, catalog: Catalog) -> list[frozenset[str]]:
    """Per name in canonical ``tokens``, the catalog parts it denotes (see module docstring)."""
    found = []
    for k, word in enumerate(tokens):
        if word not in vocab.nouns and word != "one":
            continue
        size = shape = None
        j = k - 1
        while j >= 0 and (tokens[j] in vocab.sizes or tokens[j] in vocab.shapes):
            if tokens[j] in vocab.sizes:
                size = size or tokens[j]
            else:
                shape = shape or tokens[j]
            j -= 1
        if word == "one" and size is None and shape is None:
            continue  # "the one at the top": a place, not a name
        parts = _denotes(catalog, size, shape, None if word == "one" else word)
        if parts:
            found.append(parts)
    return found


@lru_cache(maxsize=4096)
def named(text: str, catalog: Catalog) -> tuple[frozenset[str], ...]:
    """The parts each name in ``text`` denotes, in order ("the gear left of the small pin" →
    ({small, medium, big gear}, {small circular pin, small rectangular pin}))."""
    vocab = vocabulary_for(catalog)
    return tuple(names_in(tokenize(text, vocab), vocab, catalog))


def may_name(text: str, component: str, catalog: Catalog) -> bool:
    """Whether ``component`` is a part ``text`` may be about: one of those its names denote, or
    any part when it names none ("the piece on the left")."""
    names = named(text, catalog)
    return not names or any(component in n for n in names)


@lru_cache(maxsize=256)
def naming_clauses(words: str, catalog: Catalog) -> Spans:
    """The spans of the clauses of ``words`` (:func:`~covillm.grounding.clauses.clauses`) that
    name a part."""
    return tuple((b, e) for b, e in clauses(words) if named(words[b:e], catalog))


_CARRY_NOTHING = frozenset({"the", "a", "an", "and", "also", "all", "both", "two", "three",
                            "four", "five", "six", "one", ":", "is", "are", "our", "my",
                            "your", "it", "that", "this"})


def only_names(tokens: Sequence[str], assign: Mapping[str, int], vocab: Vocabulary,
               catalog: Catalog) -> bool:
    """Whether ``tokens`` only name parts ("three rectangular pins, small, medium and big") that
    the words place elsewhere: an introduction, nothing unread. A kind ("the two round pins")
    is not: the places said after it may count within that kind, which no place here can."""
    names = names_in(tokens, vocab, catalog)
    words = set(vocab.nouns) | set(vocab.sizes) | set(vocab.shapes) | _CARRY_NOTHING
    return bool(names) and all(t in words for t in tokens) and all(
        len(n) == 1 and next(iter(n)) in assign for n in names)
