"""A part as the operator names it, read at a cursor over canonical tokens.

``[size] [shape] noun`` ("the big round pin"), a size or shape with "one" for any part of it
("the big one"), unknown words before a noun (a part the catalog does not hold), pronouns ("it",
"them", "both") and demonstratives ("that pin": the pin named last), and detection ids ("#3").
"""

from __future__ import annotations

from collections.abc import Sequence

from covillm.grounding.language import Mention
from covillm.grounding.vocabulary import (
    LINKERS,
    ORDINALS,
    UNKNOWN_PART_WORDS,
    UNKNOWN_SHAPE_WORDS,
    UNKNOWN_SIZE_WORDS,
    Comparative,
    PluralNoun,
)

SIZES = frozenset({"small", "medium", "big"})
SHAPES = frozenset({"circular", "rectangular"})
NOUNS = frozenset({"gear", "pin"})
NAME_WORDS = SIZES | SHAPES | NOUNS
"""Every canonical word of a part's name."""
_SIZE, _SHAPE, _NOUN = SIZES, SHAPES, NOUNS
_ARTICLES = {"the", "a", "an", "that", "this", "one", "part", "piece", "object", "item"}


class MentionReader:
    """The cursor over a clause's tokens and the part names read at it."""

    t: list[str]
    i: int

    def at(self, k: int = 0) -> str:
        j = self.i + k
        return self.t[j] if 0 <= j < len(self.t) else ""

    def mention(self) -> Mention | None:
        """``[size] [shape] noun`` (or unknown words + noun) starting at the cursor."""
        j = self.i
        m = Mention()
        unknown: list[str] = []
        while j < len(self.t):
            w = self.t[j]
            if w in _SIZE and m.size is None and m.shape is None:
                m.size = w
            elif w in _SHAPE and m.shape is None:
                m.shape = w
            elif w in UNKNOWN_SHAPE_WORDS or w in UNKNOWN_SIZE_WORDS:
                unknown.append(w)
            elif w in _NOUN:
                m.noun = w
                j += 1
                break
            elif w in ("one", "part", "piece") and (m.size or m.shape) and not unknown:
                m.noun = "*"  # "the big one", "the round one": any part of that size or shape
                j += 1
                break
            elif w in UNKNOWN_PART_WORDS:
                unknown.append(w)
                m.unknown = " ".join([*(x for x in (m.size, m.shape) if x), *unknown])
                j += 1
                break
            else:
                break
            j += 1
        if (m.noun is None and m.unknown is None and not unknown and (m.size or m.shape)
                and (j == len(self.t) or self.t[j] in ORDINALS or self.t[j] == "last")):
            m.noun = "*"  # "... then rectangular": the adjective closes the clause
        if (m.noun is None and isinstance(m.size, Comparative) and j + 2 < len(self.t)
                and self.t[j] == "of" and self.t[j + 1] in ("the", "those", "these")
                and self.t[j + 2] in ("two", "both")):
            m.noun = "*"  # "the bigger of the two", "the bigger of those two"
            j += 3
            if j < len(self.t) and self.t[j] in _NOUN:  # "the larger of these two pins"
                m.noun = str(self.t[j])
                j += 1
        if m.noun is None and m.unknown is None:
            return None
        if unknown and m.unknown is None:
            m.unknown = " ".join([*unknown, *(x for x in (m.size, m.shape, m.noun) if x)])
        self.i = j
        return m

    def ref(self) -> Mention | int | None:
        if self.at() in ("that", "this") and (self.at(1) in ("the", "a", "an", "", ",")
                                              or self.at(1) in LINKERS):
            self.i += 1  # "the part above that is ...", "the part under that the big pin"
            return Mention(noun="it")
        demonstrative = False
        while self.at() in _ARTICLES or self.at() == "of":
            demonstrative = demonstrative or self.at() in ("that", "this")
            if self.at() == "one" and self.at(1) not in _SIZE | _SHAPE | _NOUN:
                break
            self.i += 1
        t = self.at()
        if t.startswith("id") and t[2:].isdigit():
            self.i += 1
            return int(t[2:])
        if demonstrative and t in ("one", "part", "piece"):
            self.i += 1
            return Mention(noun="it")  # "left of that one": the part named just before
        if t in ("them", "those", "these", "both"):
            self.i += 1
            return Mention(noun="them")
        if t in ("it", "that", "this"):
            self.i += 1
            return Mention(noun="it")
        m = self.mention()
        if m is not None and demonstrative and m.unknown is None:
            m.demonstrative = True
        return m


def plural_name_at(tokens: Sequence[str], i: int) -> list[str] | None:
    """The words of a name said in the plural from ``tokens[i]``: ``[size] [shape] noun`` with at
    least a size or a shape ("small gears", "big rectangular pins", "circular pins"), else
    ``None`` ("the two gears" names no one kind of part)."""
    j = i
    if j < len(tokens) and tokens[j] in _SIZE:
        j += 1
    if j < len(tokens) and tokens[j] in _SHAPE:
        j += 1
    if j == i or j >= len(tokens) or tokens[j] not in _NOUN or not isinstance(tokens[j],
                                                                              PluralNoun):
        return None
    return list(tokens[i:j + 1])
