"""Sort phrases in canonical tokens: an ordering of parts, not a place.

"(from) left to right", "biggest to smallest", "bottom up", "the gears, biggest first" start at
a side or a size; "from top left to bottom right" and "from the bottom right up" start at a
corner and run along the diagonal (the start is written ``"bottom-right"``). A size phrase is no
sort when a part noun follows its end ("small to big gear" is not read as a sort).

"Before"/"after" followed only by words for every other part ("after all of them", "before
both") place a part before or after the rest (:func:`all_others_at`).
"""

from __future__ import annotations

from collections.abc import Sequence

from covillm.grounding.vocabulary import ORDINALS, PluralNoun

SIDES = frozenset({"left", "right", "top", "bottom", "middle"})
SIZE_ENDS = frozenset({"biggest", "smallest", "big", "small"})
_TO = ("to", "->", "towards", "through")
_UPDOWN = {("top", "down"), ("top", "downwards"), ("bottom", "up"), ("bottom", "upwards"),
           ("bottom", "backwards"), ("bottom", "backward"), ("top", "forwards"),
           ("top", "forward")}  # "from the front backwards": the operator's side is the bottom
_NOUNS = frozenset({"gear", "pin"})


def sort_phrase_at(t: Sequence[str], i: int) -> tuple[str, int] | None:
    """The start of the sort phrase at ``t[i]`` and the number of tokens it spans, or ``None``."""

    def at(k: int) -> str:
        return t[i + k] if 0 <= i + k < len(t) else ""

    if at(0) in ("biggest", "smallest") and at(1) == "first":
        return at(0), 2  # "the gears, biggest first"
    if at(0) in ("top", "bottom") and at(1) in ("left", "right"):
        j = 3 if at(2) == "corner" else 2
        if at(j) in _TO:
            k = j + 2 if at(j + 1) == "the" else j + 1
            if at(k) in ("top", "bottom") and at(k + 1) in ("left", "right"):
                return f"{at(0)}-{at(1)}", k + 2  # "from top left to bottom right"
        elif (at(-1) == "from" or (at(-1) == "the" and at(-2) == "from")) and at(j) in (
                "up", "upwards", "down", "downwards", "across"):
            return f"{at(0)}-{at(1)}", j + 1  # "from the bottom right up"
    if (at(0), at(1)) in _UPDOWN:
        return at(0), 2
    j = 2 if at(1) in ("one", "part") else 1
    if at(j) not in _TO:
        return None
    j += 2 if at(j + 1) == "the" else 1
    ends = SIZE_ENDS if at(0) in SIZE_ENDS else SIDES | SIZE_ENDS
    if at(j) not in ends or (at(0) in ("small", "medium", "big") and at(j + 1) in _NOUNS):
        return None
    return at(0), j + 1


_GROUPS = frozenset({"them", "all", "both", "everything"})


def start_side_at(t: Sequence[str], i: int) -> tuple[str, int] | None:
    """ "Assemble the gears from the right": "from (the) <side>" at ``t[i]`` that ends the clause,
    after a group (a plural kind, "them", "all", "both", a row or column), is where the order
    starts; the side and the tokens it spans, or ``None``."""
    j = 2 if i + 1 < len(t) and t[i + 1] == "the" else 1
    if i + j >= len(t) or t[i + j] not in ("left", "right", "top", "bottom") or i + j + 1 != len(t):
        return None
    if not any(isinstance(x, PluralNoun) or x in _GROUPS for x in t[:i]) and not (
            _LINES & set(t[:i]) and not ORDINALS.keys() & set(t[:i])):
        return None  # (a row or column is a group too: "assemble the front row from the left")
    return t[i + j], j + 1


_LINES = frozenset({"row", "column"})


_ALL = frozenset({"all", "both", "everything", "rest", "others", "everyone"})
OTHERS = _ALL | {"of", "them", "the", "those", "these", "other", "parts", "ones", "else"}
"""The words of "all the others" ("after all of them", "before both", "after the rest")."""


def all_others_at(tokens: list[str], i: int) -> bool:
    """Whether "before"/"after" at ``tokens[i]`` is followed only by words for every other part
    ("after all of them", "after them", "before both", "after the rest", "after everything")."""
    if tokens[i] not in ("before", "after"):
        return False
    rest = tokens[i + 1:]
    end = next((k for k, w in enumerate(rest) if w not in OTHERS), len(rest))
    return end > 0 and bool(set(rest[:end]) & (_ALL | {"them", "those", "these"})) and (
        end == len(rest) or rest[end] in (".", ",", ";", "!", "?"))
