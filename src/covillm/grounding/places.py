"""The localization list's place phrases: a typed place ↔ its short text, in one module.

Every detection is listed with the places that single it out
(:func:`covillm.grounding.spatial.singled_out`); planners quote them, the validator and the
checked decoder read them back (:mod:`covillm.grounding.placing`), the phrase generator labels
its words with them. A *place* is a tuple of :mod:`~covillm.grounding.language` selectors whose
anchors are detection ids:

==============================================  ============================
place                                           text
==============================================  ============================
``(ExplicitId(3),)``                            ``id 3``
``(Extreme(LEFT),)``                            ``leftmost`` (``top-most`` …)
``(Ordinal(2, RIGHT),)``                        ``2nd from right``
``(Region("left", "top"),)``                    ``top-left corner``
``(Region(None, None),)``                       ``middle``
``(RowMember("row", "top"), Extreme(LEFT))``    ``left in top row``
``(Superlative(True),)``                        ``largest`` (``smallest``)
``(Relation(RIGHT_OF, (3,)),)``                 ``right of #3`` (``next to #3`` …)
``(Relation(BETWEEN, (1, 3)),)``                ``between #1 and #3``
==============================================  ============================

:func:`text` writes a place, :func:`parse` reads one back (``None`` for any other text), and
``parse(text(p)) == p`` for every place the list can hold.
"""

from __future__ import annotations

import re

from covillm.grounding.language import (
    ExplicitId,
    Extreme,
    Ordinal,
    Region,
    Relation,
    RelationKind,
    RowMember,
    Selector,
    Side,
    Superlative,
    ordinal_word,
)

Place = tuple[Selector, ...]

MOST = {Side.LEFT: "leftmost", Side.RIGHT: "rightmost", Side.TOP: "top-most",
        Side.BOTTOM: "bottom-most"}
"""The extreme of each side, as the list writes it."""
LISTED_RELATIONS = (RelationKind.RIGHT_OF, RelationKind.LEFT_OF, RelationKind.ABOVE,
                    RelationKind.BELOW, RelationKind.NEAR)
"""The relations to one other detection the list holds (and ``between`` two)."""

_BY_MOST = {w: s for s, w in MOST.items()}
_BY_REL = {k.words: k for k in LISTED_RELATIONS}
_RANKED = re.compile(r"(\d+)(?:st|nd|rd|th) from (left|right|top|bottom)")
_CORNER = re.compile(r"(top|bottom)-(left|right) corner")
_ROW = re.compile(r"(left|right) in (top|middle|bottom) row")
_RELATION = re.compile(r"(right of|left of|above|below|next to) #(\d+)")
_BETWEEN = re.compile(r"between #(\d+) and #(\d+)")
_ID = re.compile(r"id (\d+)")


def text(place: Place) -> str:
    """The list's words for ``place`` (table in the module docstring)."""
    match place:
        case (ExplicitId(id=n),):
            return f"id {n}"
        case (Extreme(side=side),):
            return MOST[side]
        case (Ordinal(k=k, side=side),):
            return f"{ordinal_word(k)} from {side.value}"
        case (Region(horizontal=None, vertical=None),):
            return "middle"
        case (Region(horizontal=h, vertical=v),) if h and v:
            return f"{v}-{h} corner"
        case (RowMember(axis="row", line=str(row)), Extreme(side=side)):
            return f"{side.value} in {row} row"
        case (Superlative(largest=largest, k=1, within=None),):
            return "largest" if largest else "smallest"
        case (Relation(kind=RelationKind.BETWEEN, anchors=(int(a), int(b))),):
            return f"between #{a} and #{b}"
        case (Relation(kind=kind, anchors=(int(r),)),) if kind in LISTED_RELATIONS:
            return f"{kind.words} #{r}"
    raise ValueError(f"no list phrase for the place {place!r}")


def parse(words: str) -> Place | None:
    """The place the list's words ``words`` stand for, or ``None``."""
    if words in _BY_MOST:
        return (Extreme(_BY_MOST[words]),)
    if words == "middle":
        return (Region(None, None),)
    if words in ("largest", "smallest"):
        return (Superlative(words == "largest"),)
    if m := _ID.fullmatch(words):
        return (ExplicitId(int(m.group(1))),)
    if m := _RANKED.fullmatch(words):
        return (Ordinal(int(m.group(1)), Side(m.group(2))),)
    if m := _CORNER.fullmatch(words):
        return (Region(m.group(2), m.group(1)),)  # type: ignore[arg-type]
    if m := _ROW.fullmatch(words):
        return (RowMember("row", m.group(2)), Extreme(Side(m.group(1))))
    if m := _RELATION.fullmatch(words):
        return (Relation(_BY_REL[m.group(1)], (int(m.group(2)),)),)
    if m := _BETWEEN.fullmatch(words):
        return (Relation(RelationKind.BETWEEN, (int(m.group(1)), int(m.group(2)))),)
    return None


def anchors(place: Place | None) -> tuple[int, ...]:
    """The detections a relative place is relative to ("between #1 and #3" → (1, 3))."""
    return tuple(a for sel in place or () if isinstance(sel, Relation)
                 for a in sel.anchors if isinstance(a, int))
