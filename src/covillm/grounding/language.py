"""The operator's language as data: references (a part + where it is) and orders.

A :class:`Reference` is an optional component plus a conjunction of :data:`Selector` s; the
resolver (:mod:`.resolve`) turns it into detection ids over the spatial facts
(:mod:`.spatial`), the parser (:mod:`.parse`, :mod:`.grammar`) builds it from words, and
:func:`describe` writes it back as words for questions and location facts.

Image axes, in one place: ``u`` grows to the right, ``v`` grows downwards (the overlay as the
operator sees it). The operator stands at the bottom edge of the overlay, so *front*, *the near
side*, *nearest me* and *closest to me* mean :attr:`Side.BOTTOM`; *back*, *rear*, *far* and
*furthest away* mean :attr:`Side.TOP` (:data:`DEPTH_SIDES`, :data:`NEAR_WORDS`,
:data:`FAR_WORDS`). "In front of X" is therefore "below X" and "behind X" is "above X"
(:data:`DEPTH_RELATIONS`).

Selectors (each resolves to the ids that fit best; one id = resolved, none = points at nothing,
several = ambiguous):

- :class:`ExplicitId`: "part 3", "#3";
- :class:`Extreme`: the extreme along one axis ("the leftmost", "the one at the front");
- :class:`Ordinal`: the k-th counted from a side; "the last from the left" is the 1st from the
  right, "the second to last from the left" the 2nd from the right;
- :class:`Region`: a corner ("top left"), an edge's middle ("middle left") or the middle;
- :class:`RowMember`: inside one row or column (``line``: 1-based index, a side, or middle);
  combined with another selector, that selector picks within the line;
- :class:`Relation`: right of / left of / above / below / next to / between anchor references
  (chained: an anchor is itself a reference);
- :class:`Superlative`: k-th largest / smallest image area, or highest / lowest in the picture
  (``measure="height"``: an :class:`Extreme` towards the top or bottom); ``within`` limits it to
  one kind of part ("the largest pin");
- :class:`Remaining`: the set complement, "the remaining one" / "the other one": the one
  detection no other reference of the request takes;
- :class:`Group`: the ``k`` parts nearest one side ("the three on the left", "the pair at the
  back"); combined with a pick, the pick chooses within the group;
- :class:`Clock`: the part at an hour of a clock face around the picture's centre;
- :class:`Central`: the ``k`` parts nearest the middle of the layout ("the two in the middle");
  combined with a pick, the pick chooses within them;
- :class:`Clustered`: the parts of the group, "in the cluster": every part but the one by
  itself (all of them when none stands apart);
- :class:`Isolated`: the part by itself, "the one on its own", "the part farthest from the
  others": the one whose nearest neighbour is farthest.

Orders: :class:`ExplicitOrder` (a list, "in that order", numbered lists, first/then/finally),
:class:`SortOrder` (by a side: "from left to right"; by size: "from big to small"),
:class:`RowOrder` (rows in turn, each with its own direction) and :class:`Precedence` ("X before
Y"). A subset is an order whose references cover only some detections.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Literal


class Side(StrEnum):
    """A side of the overlay: left/right along ``u``, top/bottom along ``v``."""

    LEFT = "left"
    RIGHT = "right"
    TOP = "top"
    BOTTOM = "bottom"

    @property
    def opposite(self) -> Side:
        return _OPPOSITE[self]

    @property
    def axis(self) -> Literal["u", "v"]:
        return "u" if self in (Side.LEFT, Side.RIGHT) else "v"


_OPPOSITE = {Side.LEFT: Side.RIGHT, Side.RIGHT: Side.LEFT, Side.TOP: Side.BOTTOM,
             Side.BOTTOM: Side.TOP}

DEPTH_SIDES: dict[str, Side] = {
    "front": Side.BOTTOM, "frontmost": Side.BOTTOM, "foremost": Side.BOTTOM,
    "back": Side.TOP, "rear": Side.TOP, "rearmost": Side.TOP, "backmost": Side.TOP,
}
"""Depth words as image sides: the operator's side (the front) is the bottom of the overlay."""

FAR_WORDS = frozenset({"far", "farther", "further", "farthest", "furthest"})
"""Away from the operator (:attr:`Side.TOP`), unless they only intensify a side ("far left")."""

NEAR_WORDS = frozenset({"near", "nearer", "nearest", "closest", "close", "closer"})
"""Towards the operator (:attr:`Side.BOTTOM`) when said of the operator ("closest to me", "the
near side", "the near one", "near left"); otherwise "near X" is the relation *next to* X.
"Far left" is the leftmost part, unless the same words also say "near left": then it is the
back left."""

OPERATOR_WORDS = frozenset({"me", "us", "myself", "operator", "you"})
PICTURE_MIDDLE = "picturemiddle"
"""The token of "the centre of the picture" (:class:`Region` with ``picture``)."""
"""Who "near"/"far" are measured from when they name a side."""

DEPTH_RELATIONS: dict[str, str] = {"in front of": "below", "behind": "above"}
"""'in front of X' = below X, 'behind X' = above X (the operator looks from the bottom edge)."""


class RelationKind(StrEnum):
    RIGHT_OF = "rightof"
    LEFT_OF = "leftof"
    ABOVE = "above"
    BELOW = "below"
    NEAR = "near"
    BETWEEN = "between"
    ABOVE_LEFT = "aboveleft"
    ABOVE_RIGHT = "aboveright"
    BELOW_LEFT = "belowleft"
    BELOW_RIGHT = "belowright"
    OPPOSITE = "opposite"
    """Diagonally opposite: nearest the anchor's reflection through the layout's centre."""

    @property
    def words(self) -> str:
        return _REL_WORDS[self]

    @property
    def arity(self) -> int:
        return 2 if self is RelationKind.BETWEEN else 1


_REL_WORDS = {RelationKind.RIGHT_OF: "right of", RelationKind.LEFT_OF: "left of",
              RelationKind.ABOVE: "above", RelationKind.BELOW: "below",
              RelationKind.NEAR: "next to", RelationKind.BETWEEN: "between",
              RelationKind.ABOVE_LEFT: "above and left of",
              RelationKind.ABOVE_RIGHT: "above and right of",
              RelationKind.BELOW_LEFT: "below and left of",
              RelationKind.BELOW_RIGHT: "below and right of",
              RelationKind.OPPOSITE: "diagonally opposite"}


@dataclass
class Mention:
    """A part as named: canonical words (``[size] [shape] noun``), or the unknown words it used.

    ``noun`` is ``"*"`` for "the big one" (any part of that size) and ``"it"`` / ``"it2"`` /
    ``"them"`` for pronouns resolved against the parts named just before. The resolver turns a
    mention into a catalog name (a short one, "the gear", stands for the one full name it fits).
    """

    size: str | None = None
    shape: str | None = None
    noun: str | None = None
    unknown: str | None = None
    demonstrative: bool = False
    """Said with "that"/"this" ("that pin"): the part of that kind named last."""

    @property
    def text(self) -> str:
        if self.unknown:
            return self.unknown
        noun = "one" if self.noun == "*" else self.noun
        return " ".join(w for w in (self.size, self.shape, noun) if w)

    @property
    def is_anaphor(self) -> bool:
        return self.noun in ("it", "it2")


@dataclass(frozen=True)
class ExplicitId:
    id: int


@dataclass(frozen=True)
class Extreme:
    side: Side


@dataclass(frozen=True)
class Ordinal:
    """The ``k``-th from ``side`` (k = 1 is the :class:`Extreme`)."""

    k: int
    side: Side


@dataclass(frozen=True)
class Region:
    """Nearest an anchor of the parts' bounding box; ``None`` on an axis means its middle.
    ``picture``: "the centre of the picture", nearest the image's centre, not the parts'."""

    horizontal: Literal["left", "right"] | None
    vertical: Literal["top", "bottom"] | None
    picture: bool = False


@dataclass(frozen=True)
class RowMember:
    """Inside one row (``axis="row"``) or column; ``line`` is 1-based (-1: last), a side or
    ``"middle"``."""

    axis: Literal["row", "column"]
    line: int | str


@dataclass(frozen=True)
class Relation:
    """``kind`` relative to ``anchors`` (one, two for "between"); an anchor is a part as named
    (placed by its own reference: relations chain) or a detection id."""

    kind: RelationKind
    anchors: tuple[Mention | int, ...]


@dataclass(frozen=True)
class Superlative:
    """The ``k``-th largest (or smallest) image area, optionally among parts of one noun."""

    largest: bool
    k: int = 1
    within: str | None = None


@dataclass(frozen=True)
class Remaining:
    """"The remaining one", "the other one": the detection no other reference takes."""


@dataclass(frozen=True)
class Group:
    """The ``k`` parts nearest ``side``, set apart from the rest by a gap along that axis."""

    side: Side
    k: int


@dataclass(frozen=True)
class Clock:
    """The part at ``hour`` o'clock around the picture's centre (:mod:`~.clock`)."""

    hour: int


@dataclass(frozen=True)
class Central:
    """The ``k`` parts nearest the centre ``c`` of the parts' bounding box,
    :math:`\\operatorname{arg\\,min}_k \\lVert p_i - c \\rVert`, none when the ``k``-th and the
    next are level."""

    k: int


@dataclass(frozen=True)
class Clustered:
    """"In the group": every part but the one :class:`Isolated` picks (all when it picks none or
    several)."""


@dataclass(frozen=True)
class Isolated:
    """"The one by itself": the part whose nearest neighbour is farthest,
    :math:`\\arg\\max_i \\min_{j \\ne i} \\lVert p_i - p_j \\rVert` (a margin to the runner-up)."""


Selector = (ExplicitId | Extreme | Ordinal | Region | RowMember | Relation | Superlative
            | Remaining | Isolated | Group | Central | Clustered | Clock)


@dataclass(frozen=True)
class Reference:
    """A part as the operator points at it: an optional mention and selectors that all hold.

    At most one *pick* (:class:`Extreme`, :class:`Ordinal`, :class:`Region`,
    :class:`Superlative`, :class:`Isolated`) per reference; :class:`RowMember`, :class:`Group`
    and a directional :class:`Relation` narrow the candidates it picks from.
    """

    mention: Mention | None
    selectors: tuple[Selector, ...] = field(default_factory=tuple)


PICKS = (Extreme, Ordinal, Region, Superlative, Isolated, Clock)


# ---------------------------------------------------------------- orders
@dataclass(frozen=True)
class ExplicitOrder:
    """Components in the order said (a list, first/then/finally, "in that order")."""

    components: tuple[str, ...]


@dataclass(frozen=True)
class SortOrder:
    """Every part (or those named) sorted from ``start``: a side, or "biggest"/"smallest"."""

    start: Side | Literal["biggest", "smallest"]


@dataclass(frozen=True)
class RowOrder:
    """Lines in turn ("bottom row first, right to left, then the top row"): each ``(line, side
    the line starts from)``."""

    axis: Literal["row", "column"]
    lines: tuple[tuple[int | str, Side], ...]


@dataclass(frozen=True)
class Precedence:
    """``first`` is assembled before ``then``."""

    first: str
    then: str


Order = ExplicitOrder | SortOrder | RowOrder | Precedence


# ---------------------------------------------------------------- words
def ordinal_word(k: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``4th``, ... as prompts and questions write ranks."""
    return {1: "1st", 2: "2nd", 3: "3rd"}.get(k, f"{k}th")


_MOST = {Side.LEFT: "the leftmost part", Side.RIGHT: "the rightmost part",
         Side.TOP: "the topmost part", Side.BOTTOM: "the lowest part"}


def describe(sel: Selector) -> str:
    """A selector as a phrase for the operator: "the leftmost part", "right of the small gear"."""
    if isinstance(sel, ExplicitId):
        return f"part {sel.id}"
    if isinstance(sel, Extreme):
        return _MOST[sel.side]
    if isinstance(sel, Ordinal):
        return f"{ordinal_word(sel.k)} from the {sel.side}"
    if isinstance(sel, Region):
        if sel.horizontal is None and sel.vertical is None:
            return "the middle"
        return f"the {sel.vertical or 'middle'} {sel.horizontal or 'middle'}"
    if isinstance(sel, RowMember):
        line = ordinal_word(sel.line) if isinstance(sel.line, int) and sel.line > 0 else (
            "last" if isinstance(sel.line, int) else sel.line)
        return f"the {line} {sel.axis}"
    if isinstance(sel, Relation):
        refs = [f"part {a}" if isinstance(a, int) else f"the {a.text}" for a in sel.anchors]
        return f"{sel.kind.words} {' and '.join(refs)}"
    if isinstance(sel, Superlative):
        nth = "" if sel.k == 1 else f"{ordinal_word(sel.k)} "
        kind = f" {sel.within}" if sel.within else ""
        return nth + ("biggest" if sel.largest else "smallest") + kind
    if isinstance(sel, Isolated):
        return "the part by itself"
    if isinstance(sel, Group):
        return f"the {sel.k} parts on the {sel.side}"
    if isinstance(sel, Central):
        return f"the {sel.k} parts in the middle"
    if isinstance(sel, Clock):
        return f"the part at {sel.hour} o'clock"
    if isinstance(sel, Clustered):
        return "the group"
    return "the remaining one"


def describe_all(selectors: tuple[Selector, ...]) -> str:
    return ", ".join(describe(s) for s in selectors)
