"""Shorthand typed at the cell: corners as two letters, arrows and bare numbers as an order.

- ``TL`` / ``TR`` / ``BL`` / ``BR`` are the corners, ``col`` a column, ``diag`` the diagonal
  (:func:`expand`, on raw words; the size, shape and side abbreviations — ``sm``, ``med``,
  ``lg``, ``circ``, ``L``, ``R``, ``btm`` — are synonyms in :mod:`covillm.grounding.vocabulary`);
- an arrow orders ("btm -> mid -> top", "big gear -> med gear", "#1 -> #3") unless it links a
  place or an id to a part's name ("top left -> small gear", "#3 -> small gear"): then it stays
  the linker ``->`` (:func:`orders`);
- a bare number before a part's name labels it ("1 big gear, 2 small circular pin"), and
  "by number, 1 to 4" is the ids in turn;
- bare numbers in an order are the overlay's ids: "order 2,1,5", "do 3 first then 1", "1 -> 2 -> 4",
  spelled too ("in the order two, three, one").
"""

from __future__ import annotations

import re

from covillm.grounding.language import Side
from covillm.grounding.mentions import NAME_WORDS
from covillm.grounding.vocabulary import NUMBER_WORDS

CORNERS: dict[str, tuple[str, ...]] = {
    "tl": ("top", "left"), "tr": ("top", "right"), "bl": ("bottom", "left"),
    "br": ("bottom", "right"),
}
WORDS: dict[str, tuple[str, ...]] = {
    **CORNERS, "col": ("column",), "cols": ("columns",), "diag": ("diagonal",),
    "pls": ("please",), "plz": ("please",),
}


def expand(word: str) -> tuple[str, ...]:
    """The words a shorthand ``word`` stands for (the word itself when it is none)."""
    return WORDS.get(word, (word,))


_LABEL_BEFORE = frozenset({",", ":", ";", "and", "\n"})
_PLACE = frozenset({"left", "right", "top", "bottom", "middle", "corner"})
_ID = re.compile(r"id\d+|\d")
_SIDES = frozenset(s.value for s in Side)
_ENDS = frozenset({".", ";", "!", "?", "\n"})
_ORDER_WORDS = frozenset({"order", "sequence", "then"})
_VERBS = frozenset({"do", "install", "assemble", "insert", "put", "start", "begin", "with", "be",
                    "last", "finally", "lastly", "first", "next"})
_POSITIONS = frozenset({"first", "last", "next", "second", "third"})


def orders(tokens: list[str]) -> list[str]:
    """``tokens`` with ordering arrows as ``then`` and the ids of a bare-number order as
    ``idN`` (module docstring)."""
    out = _id_ranges(tokens)
    start = 0
    for end in [*(i for i, t in enumerate(out) if t in _ENDS), len(out)]:
        _sentence(out, start, end)
        start = end + 1
    return out


def _id_ranges(tokens: list[str]) -> list[str]:
    """ "by number, 1 to 4" / "4 to 1": the ids from one to the other, in turn."""
    out: list[str] = []
    i = 0
    while i < len(tokens):
        a, mid, b = [*tokens[i:i + 3], "", "", ""][:3]
        if (a.isdigit() and len(a) == 1 and mid == "to" and b.isdigit() and len(b) == 1
                and a != b and {"number", "numbers", "id", "ids"} & set(tokens[max(0, i - 4):i])):
            step = 1 if int(b) > int(a) else -1
            ids = [f"id{n}" for n in range(int(a), int(b) + step, step)]
            out.extend(x for n in ids for x in ("then", n))
            out.pop(len(out) - 2 * len(ids))  # no "then" before the first
            i += 3
            continue
        out.append(tokens[i])
        i += 1
    return out


def _sentence(t: list[str], a: int, b: int) -> None:
    for i in range(a, b - 1):
        if (t[i].isdigit() and len(t[i]) == 1 and (i == a or t[i - 1] in _LABEL_BEFORE)
                and t[i + 1] in NAME_WORDS):
            t[i] = f"id{t[i]}"  # "1 big gear, 2 small circular pin": a label and its part
    for i in range(a + 1, b):
        if _after_name(t, i, a, b):
            t[i] = f"id{t[i]}"  # "the medium gear 4", "small round pin at 3": its label
    arrows = [i for i in range(a, b) if t[i] == "->"]
    for i in arrows:
        prev = t[i - 1] if i > a else ""
        nxt = t[i + 1] if i + 1 < b else ""
        if len(arrows) == 1 and prev in _SIDES and Side(prev).opposite.value == nxt:
            t[i] = "to"  # "left -> right": a direction
            continue
        ordering = (len(arrows) >= 2 or prev in ("gear", "pin")
                    or (_ID.fullmatch(prev) is not None and _ID.fullmatch(nxt) is not None)
                    or (prev in _PLACE and nxt in _PLACE))
        if ordering:
            t[i] = "then"
    said = set(t[a:b])
    if said <= {",", "then", "and"} | {str(n) for n in range(1, 10)} and len(said) > 1:
        for i in range(a, b):  # "1, 2, 3." alone: the ids in turn
            t[i] = "then" if t[i] == "," else t[i]
    elif not said & (_ORDER_WORDS | _VERBS | {"build"}):
        return
    numbers = [i for i in range(a, b) if (t[i].isdigit() and len(t[i]) == 1)
               or NUMBER_WORDS.get(t[i], 10) < 10]
    if len(numbers) < 2:
        return
    # every number stands between order marks: "order 2 , 1 , 5", "3 then 1"
    seps = {",", "then", "and", ":", "order", "sequence"}
    if all((i == a or t[i - 1] in seps | _VERBS) and (i + 1 == b or t[i + 1] in seps | _ENDS
                                                      | _POSITIONS) for i in numbers):
        for i in numbers:
            t[i] = f"id{NUMBER_WORDS.get(t[i], t[i])}"


_UNITS = frozenset({"o'clock", "oclock", "clock", "mm", "cm", "millimetres", "millimeters",
                    "parts", "part", "pins", "pin", "gears", "gear", "of", "x", "by"})


def _after_name(t: list[str], i: int, a: int, b: int) -> bool:
    """Whether the single digit ``t[i]`` is a label said right after a part's name ("the medium
    gear 4", "the medium rectangular pin at 4", "big one is 3"), not a count, a size or an hour."""
    if not (t[i].isdigit() and len(t[i]) == 1) or (i + 1 < b and t[i + 1] in _UNITS):
        return False
    if i + 2 < len(t) and t[i + 1] in (".", ")") and t[i + 2] in NAME_WORDS:
        return False  # "1. small gear 2. small circular pin": the next item's number
    before = t[i - 1]
    if before in ("at", "is", "=") and i - 2 >= a:
        before = t[i - 2]
        if t[i - 1] == "at" and before in _PLACE:
            return True  # "the big gear front right at 4"
    return before in ("gear", "pin", "one")

