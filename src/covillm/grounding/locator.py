"""Every spatial constraint one clause puts on a part, and how later words refine it.

A :class:`Locator` holds what the words said (an id, sides, an ordinal, a row or column, a
relation to other parts, a size rank, "the remaining one", "the one by itself");
:attr:`Locator.selectors` turns it into the typed selectors of
:mod:`covillm.grounding.language` that the resolver reads.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from covillm.grounding.language import (
    Central,
    Clock,
    Clustered,
    ExplicitId,
    Extreme,
    Group,
    Isolated,
    Mention,
    Ordinal,
    Reference,
    Region,
    Relation,
    RelationKind,
    Remaining,
    RowMember,
    Selector,
    Side,
    Superlative,
    describe_all,
)

_SIDE_OF: dict[str, tuple[str | None, str | None]] = {
    "below": (None, "bottom"), "above": (None, "top"), "leftof": ("left", None),
    "rightof": ("right", None)}
"""The side (``h``, ``v``) each directional relation points to: a side said after the relation,
the same way, says it again."""


@dataclass
class Locator:
    """Every spatial constraint of one clause (see :mod:`covillm.grounding.spatial`)."""

    words: list[str] = field(default_factory=list)
    id: int | None = None
    h: str | None = None
    v: str | None = None
    ordinal: tuple[int, str] | None = None
    line: tuple[str, str | int] | None = None
    relation: str | None = None
    refs: list[Mention | int] = field(default_factory=list)
    size: tuple[bool, int] | None = None
    remaining: bool = False
    isolated: bool = False
    group: tuple[str, int] | None = None  # the k parts nearest a side (or "middle"): (side, k)
    cluster: bool = False  # "in the group": all but the part by itself
    picture: bool = False  # "the centre of the picture": the image's middle
    clock: int | None = None  # "at three o'clock": the hour around the picture's centre

    @property
    def empty(self) -> bool:
        return (self.id is None and self.h is None and self.v is None and self.ordinal is None
                and self.line is None and self.relation is None and self.size is None
                and not self.remaining and not self.isolated and self.group is None
                and not self.cluster and self.clock is None)

    @property
    def selectors(self) -> tuple[Selector, ...]:
        """What the clause said, as typed selectors (:mod:`covillm.grounding.language`)."""
        out: list[Selector] = []
        if self.id is not None:
            out.append(ExplicitId(self.id))
        if self.line is not None:
            axis, sel = self.line
            out.append(RowMember("row" if axis == "row" else "column", sel))
        if self.group is not None:
            side, k = self.group
            out.append(Central(k) if side == "middle" else Group(Side(side), k))
        if self.cluster:
            out.append(Clustered())
        pick = self._pick()
        if pick is not None and not isinstance(pick, Superlative):
            out.append(pick)
        if self.relation is not None:
            out.append(Relation(RelationKind(self.relation), tuple(self.refs)))
        if isinstance(pick, Superlative):
            out.append(pick)
        if self.remaining and not out:
            out.append(Remaining())
        return tuple(out)

    def _pick(self) -> Selector | None:
        if self.ordinal is not None:
            return Ordinal(self.ordinal[0], Side(self.ordinal[1]))
        if self.h and self.v and not (self.h == "middle" and self.v == "middle"):
            return Region(None if self.h == "middle" else self.h,  # type: ignore[arg-type]
                          None if self.v == "middle" else self.v)  # type: ignore[arg-type]
        if self.h == "middle" or self.v == "middle":
            return Region(None, None, self.picture)
        side = self.h or self.v
        if side:
            return Extreme(Side(side))
        if self.size is not None:
            return Superlative(self.size[0], self.size[1])
        if self.isolated:
            return Isolated()
        if self.clock is not None:
            return Clock(self.clock)
        return None

    @property
    def reference(self) -> Reference:
        return Reference(None, self.selectors)

    @property
    def text(self) -> str:
        return describe_all(self.selectors) or ", ".join(self.words)

    def add_direction(self, t: str, nxt: str) -> int:
        """A side word ``t`` (followed by ``nxt``) said of this place, in place; the tokens read.

        "left row"/"top column" name a line; "left"/"right" set the horizontal side, "top"/"bottom"
        the vertical one; "middle" is the middle of the axis no other word names ("middle left"
        → vertical middle, "top middle" → horizontal middle)."""
        if nxt in ("row", "column"):
            self.line = (nxt, t)
            self.words.append(f"{t} {nxt}")
            return 2
        self.words.append(t)
        if t in ("left", "right"):
            self.h = t
        elif t in ("top", "bottom"):
            self.v = t
        elif self.h is None and nxt in ("left", "right"):
            self.v = "middle"
        elif self.v is None and nxt in ("top", "bottom"):
            self.h = "middle"
        elif self.h is not None and self.v is None:
            self.v = "middle"
        elif self.v is not None and self.h is None:
            self.h = "middle"
        else:
            self.h = self.h or "middle"
            self.v = self.v or "middle"
        return 1

    def rank_within_side(self) -> None:
        """ "The second part from the top on the left side": a rank along one axis and a side
        on the other is the rank within that side's column (or row), in place."""
        if self.ordinal is None or self.line is not None or self.relation is not None:
            return
        side = self.ordinal[1]
        if side in ("top", "bottom") and self.h in ("left", "right") and self.v is None:
            self.line, self.h = ("column", self.h), None
        elif side in ("left", "right") and self.v in ("top", "bottom") and self.h is None:
            self.line, self.v = ("row", self.v), None

    def refined_by(self, nearer: Locator) -> Locator:
        """This place narrowed by words said after it ("right of it, at the top"): every
        constraint of ``nearer`` replaces or adds to this one's (its relation too, when it has
        one); the words are both."""
        out = dataclasses.replace(self, words=[*self.words, *nearer.words],
                                  refs=list(self.refs))
        side = _SIDE_OF.get(self.relation or "")
        if side is not None and nearer.relation is None and (nearer.h, nearer.v) == side and (
                dataclasses.replace(nearer, words=[], h=None, v=None).empty):
            return out  # "just in front of it, closer to you": the relation said again
        for f in dataclasses.fields(self):
            if f.name in ("words", "refs"):
                continue
            value = getattr(nearer, f.name)
            if f.name in ("h", "v") and value == "middle" and getattr(self, f.name):
                continue  # "at the top, in the middle": the middle of the top, not the centre
            if value is not None and value is not False:
                setattr(out, f.name, value)
        if nearer.relation is not None:
            out.refs = list(nearer.refs)
        return out

