"""Depth words as image sides: the operator stands at the bottom edge of the overlay.

"in front of" → ``below``, "behind" → ``above``, "front" / "back" / "rear" → a side, "far" (not
before a side: "far left" stays left), "closest to me", "nearest to where I'm standing", "the
near side" → the bottom; "from near to far" starts at the front (the meanings themselves live in
:mod:`covillm.grounding.language`).
"""

from __future__ import annotations

import itertools

from covillm.grounding.language import (
    DEPTH_RELATIONS,
    DEPTH_SIDES,
    FAR_WORDS,
    NEAR_WORDS,
    OPERATOR_WORDS,
    PICTURE_MIDDLE,
    Side,
)
from covillm.grounding.vocabulary import DIR_WORDS


def depth_at(w: list[str], i: int) -> tuple[str, int] | None:
    """A depth phrase at ``w[i]`` as ``(canonical token, words read)``, else ``None``:
    "in front of" → ``below``, "behind" → ``above``, "front"/"back"/"rear" → a side, "far"
    (not before a side: "far left" stays left) and "closest to me" / "the near side" → a side."""
    t = w[i]
    nxt = w[i + 1] if i + 1 < len(w) else ""
    after = w[i + 2] if i + 2 < len(w) else ""
    if t == "in" and nxt == "front" and after == "of":
        return DEPTH_RELATIONS["in front of"], 3
    if t == "behind":
        return DEPTH_RELATIONS["behind"], 1
    if t in DEPTH_SIDES:
        return DEPTH_SIDES[t].value, 1
    if t in FAR_WORDS:
        j = i + 1
        while j < len(w) and w[j] in ("to", "the", "on", "towards", "toward", "at", "over"):
            j += 1
        if j < len(w) and (w[j] in DIR_WORDS or w[j] == "corner" or w[j] in DEPTH_SIDES):
            if j == i + 1 and w[j] in ("left", "right") and _says_near_side(w):
                return Side.TOP.value, 1  # "far left" against "near left": the back left
            return None  # "furthest to the right": an intensifier of the side
        if nxt == "from":
            if after in OPERATOR_WORDS:
                return Side.TOP.value, 3
            if after == "the" and i + 3 < len(w) and w[i + 3] in OPERATOR_WORDS:
                return Side.TOP.value, 4
            return None
        return Side.TOP.value, 2 if nxt in ("away", "end", "side", "edge") else 1
    if t in NEAR_WORDS:
        j = i + 2 if nxt == "to" else i + 1
        if j < len(w) and w[j] == "where":  # "nearest to where I'm standing": the front
            k = j + 1
            while k < len(w) and w[k] in _WHERE_I_AM:
                k += 1
            if k > j + 1:
                return Side.BOTTOM.value, k - i
        if nxt in ("to", "towards", "toward") and after in FAR_WORDS:
            return Side.BOTTOM.value, 1  # "from near to far": from the front
        if nxt in OPERATOR_WORDS:
            return Side.BOTTOM.value, 2
        if nxt == "to" and after in OPERATOR_WORDS:
            return Side.BOTTOM.value, 3
        if nxt == "to" and after == "the" and i + 3 < len(w) and w[i + 3] in OPERATOR_WORDS:
            return Side.BOTTOM.value, 4
        if t == "near" and nxt in ("side", "end", "edge"):
            return Side.BOTTOM.value, 2
        if nxt in _NEAR_FOLLOWERS and after != "to":
            return Side.BOTTOM.value, 1  # "the near one", "near left", "Near: ...", "the close one"
    return None


_WHERE_I_AM = frozenset({"i", "i'm", "am", "we", "we're", "are", "standing", "stand", "sit",
                         "sitting", "work", "working"})
_NEAR_FOLLOWERS = frozenset({"one", "part", "piece", "left", "right", "row", ":", ",", ".", "",
                             "corner", "lefthand", "righthand", "leftmost", "rightmost"})


def _says_near_side(w: list[str]) -> bool:
    """Whether the words use "near" for the operator's side next to a side ("near left")."""
    return any(a in NEAR_WORDS and b in ("left", "right") for a, b in itertools.pairwise(w))


def at_the_centre(t: list[str]) -> list[str]:
    """ "the part closest to the centre (of the picture)" is the part in the centre: the centre is
    a place, no part to be near (a row or column after "middle" stays a line)."""
    out: list[str] = []
    i = 0
    while i < len(t):
        j = i + 1 + (t[i + 1:i + 2] == ["to"])
        if (t[i] == "near" and t[j:j + 1] == ["the"] and t[j + 1:j + 2] and t[j + 1] in (
                PICTURE_MIDDLE, "middle", "centre", "center")
                and t[j + 2:j + 3] not in (["row"], ["column"], ["of"])):
            out += ["in", "the", t[j + 1]]
            i = j + 2
            continue
        out.append(t[i])
        i += 1
    return out
