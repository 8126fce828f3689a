"""A pick among several parts that share a name: "the left one of the two small gears at the
bottom", "then the upper one of both big gears".

The words say two things at once: that a group of parts shares one name (the count, the name in
the plural and the group's place) and which of them is meant (the side before "one of"). The
tokens are split into those two statements before the clauses are parsed, so each is read by the
rule made for it: ``just the left small gear . two small gears at the bottom``. The group is a fact
about several parts (:func:`~covillm.grounding.groups.shared_count`); the pick is a place said
for the shared name, read among the group's parts only (:func:`~covillm.grounding.resolve.sharing`).
The pick stays where it was said ("just …", "and then …"): it is the part asked for.
"""

from __future__ import annotations

from covillm.grounding.mentions import plural_name_at
from covillm.grounding.vocabulary import NUMBER_WORDS

_PICK_SIDES = frozenset({"left", "right", "top", "bottom", "middle"})
"""The side words that may stand before "one of the …" ("the left one", "the top one")."""
_ENDS = frozenset({",", ".", ";", "!", "?", "then", "and", "&", "/", ":"})
"""Where the group's place ends."""


def split_picks(tokens: list[str]) -> list[str]:
    """``tokens`` with each "the <side> one of the <count> <name>s <place>" split into the pick,
    left where it was said, and the group, said as a sentence of its own at the end of the
    message, where it cannot be read as a step or as the part a "then" follows (module
    docstring); other words unchanged."""
    out = list(tokens)
    groups: list[list[str]] = []
    i = len(out) - 1
    while i >= 0:
        got = _pick_at(out, i)
        if got is not None:
            start, end, sides, count, name = got
            groups.insert(0, [".", count, *name,
                              *out[start + 5 + len(name) + len(sides):end]])
            out[start:end] = ["the", *sides, *name[:-1], str(name[-1])]
        i -= 1
    return [*out, *(t for g in groups for t in g)]


def _pick_at(t: list[str], j: int) -> tuple[int, int, list[str], str, list[str]] | None:
    """(start, end, side words, count word, name words) of a pick starting at "the" ``t[j]``."""
    if t[j] != "the":
        return None
    k = j + 1
    while k < len(t) and t[k] in _PICK_SIDES:
        k += 1
    sides = t[j + 1:k]
    if not sides or t[k:k + 3] != ["one", "of", "the"] or k + 3 >= len(t):
        return None
    count = t[k + 3]
    if NUMBER_WORDS.get(count, 0) < 2 and count != "both":
        return None
    name = plural_name_at(t, k + 4)
    if name is None:
        return None  # a size or a shape is needed: "the two gears" names no one part
    n = k + 3 + len(name)
    end = n + 1
    while end < len(t) and t[end] not in _ENDS:
        end += 1
    return j, end, sides, count, name
