"""Spatial facts per detection, in the image as the operator sees the overlay.

Image axes: ``u`` grows to the right (columns), ``v`` grows downwards (rows); "left" is small ``u``,
"top" is small ``v``. Every selector returns the ids of the detections that fit best: one id means
the cue resolved, none means it points at nothing, several mean it is ambiguous. Two values count
as equal when they differ by at most ``tol`` pixels (``tol`` relative for areas), so "the leftmost"
of two parts standing side by side vertically is ambiguous rather than guessed.

Selectors:

- ``extreme``: smallest or largest coordinate (leftmost, topmost, ...);
- ``ranked``: the k-th from a side; it must be separated from its neighbours by more than ``tol``;
- ``anchored``: nearest to an anchor of the parts' bounding box (corners: top left = (u_min, v_min);
  "middle" = the box centre on the axes not named);
- ``lines``: rows (or columns) as clusters of ``v`` (or ``u``) split at gaps above ``line_gap``;
- ``relation``: right of / left of / above / below a reference: in the 90° cone around that
  direction (else the half-plane), the part with the lowest ``along + 2·across`` (distance along
  the direction plus twice the offset across it: "right of" prefers what is level with the
  reference), with a margin to the runner-up;
- ``nearest``: next to / beside / closest to a reference;
- ``between``: a part whose projection on the segment A-B falls inside it, nearest the segment;
- ``by_size``: biggest or smallest image area (k-th), areas within 10 % count as equal;
- ``isolated``: the part by itself, farthest from its nearest neighbour, clearly so;
- ``group``: the k parts nearest a side, when a gap above ``tol`` sets them apart.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from covillm.grounding import places
from covillm.grounding.language import (
    Extreme,
    Ordinal,
    Region,
    Relation,
    RelationKind,
    RowMember,
    Side,
    Superlative,
    ordinal_word,
)
from covillm.perception.detections import DetectionsFile

TOL_PX = 15.0
MARGIN_PX = 20.0
LINE_GAP_PX = 40.0
AREA_TOL = 0.10


@dataclass(frozen=True)
class Point:
    id: int
    u: float
    v: float
    area: float


@dataclass(frozen=True)
class DetectionFacts:
    """What an operator could say about one detection (ranks count from 1)."""

    id: int
    pixel: tuple[float, float]
    rank_from_left: int
    rank_from_top: int
    region: str
    size_rank: int

    def describe(self) -> str:
        return (f"part {self.id}: {self.region}, {ordinal(self.rank_from_left)} from the left, "
                f"{ordinal(self.rank_from_top)} from the top, {ordinal(self.size_rank)} largest")


ordinal = ordinal_word
"""``1st``, ``2nd``, … (one function: :func:`covillm.grounding.language.ordinal_word`)."""


def points_of(detections: DetectionsFile) -> list[Point]:
    return [Point(d.id, float(d.pixel[0]), float(d.pixel[1]), float(d.area_px))
            for d in detections.detections]


def region(u: float, v: float, width: float, height: float) -> str:
    """Image thirds: ``top|middle|bottom`` × ``left|centre|right`` ("middle centre" = "centre")."""
    col = "left" if u < width / 3 else ("right" if u >= 2 * width / 3 else "centre")
    row = "top" if v < height / 3 else ("bottom" if v >= 2 * height / 3 else "middle")
    if row == "middle" and col == "centre":
        return "centre"
    return f"{row} {col}"


def _rank(values: dict[int, float]) -> dict[int, int]:
    order = sorted(values, key=lambda i: (values[i], i))
    return {i: k + 1 for k, i in enumerate(order)}


def facts(detections: DetectionsFile) -> list[DetectionFacts]:
    """Per-detection ranks and image region (for prompts and for explaining questions)."""
    pts = points_of(detections)
    w = detections.frame.intrinsics.width
    h = detections.frame.intrinsics.height
    left = _rank({p.id: p.u for p in pts})
    top = _rank({p.id: p.v for p in pts})
    size = _rank({p.id: -p.area for p in pts})
    return [DetectionFacts(p.id, (p.u, p.v), left[p.id], top[p.id], region(p.u, p.v, w, h),
                           size[p.id]) for p in pts]


def _coord(p: Point, side: str) -> float:
    """A coordinate that grows towards ``side``."""
    return {"left": -p.u, "right": p.u, "top": -p.v, "bottom": p.v}[side]


LEAD_RATIO = 0.1
"""How far the extreme part must lead the runner-up towards the side, at least, as a share of
how far apart the two are across that axis."""


def extreme(points: Sequence[Point], side: str, tol: float = TOL_PX) -> list[int]:
    """The part farthest towards ``side``: it must lead the runner-up by more than ``tol`` and by
    at least :data:`LEAD_RATIO` of their offset across the axis (two parts one above the other,
    20 px apart sideways, have no "left one": both are returned)."""
    ids = ranked(points, side, 1, tol)
    if len(ids) == 1 and len(points) > 1:
        a, b = sorted(points, key=lambda p: -_coord(p, side))[:2]
        cross = abs(a.v - b.v) if side in ("left", "right") else abs(a.u - b.u)
        if _coord(a, side) - _coord(b, side) <= LEAD_RATIO * cross:
            return [a.id, b.id]
    return ids


def ranked(points: Sequence[Point], side: str, k: int, tol: float = TOL_PX) -> list[int]:
    """The k-th part counted from ``side`` (k = 1 is the extreme); ties within ``tol`` → all."""
    if k < 1 or k > len(points):
        return []
    order = sorted(points, key=lambda p: -_coord(p, side))
    target = _coord(order[k - 1], side)
    return [p.id for p in order if abs(_coord(p, side) - target) <= tol]


def _best(scored: list[tuple[float, int]], margin: float) -> list[int]:
    """Ids whose score is within ``margin`` of the lowest score."""
    if not scored:
        return []
    scored = sorted(scored)
    return [i for s, i in scored if s - scored[0][0] <= margin]


def anchor(points: Sequence[Point], horizontal: str | None, vertical: str | None
           ) -> tuple[float, float]:
    """The anchor a place names on the parts' bounding box: a side's edge on each axis it names,
    the box centre on an axis it does not; "the middle" (neither) is the parts' mean, which a lone
    outlier (one part above a row) moves less than it moves the box centre."""
    if horizontal is None and vertical is None:
        return sum(p.u for p in points) / len(points), sum(p.v for p in points) / len(points)
    u0, u1 = min(p.u for p in points), max(p.u for p in points)
    v0, v1 = min(p.v for p in points), max(p.v for p in points)
    return ({"left": u0, "right": u1}.get(horizontal or "middle", (u0 + u1) / 2),
            {"top": v0, "bottom": v1}.get(vertical or "middle", (v0 + v1) / 2))


def anchored(points: Sequence[Point], horizontal: str | None, vertical: str | None,
             margin: float = MARGIN_PX) -> list[int]:
    """Nearest to an anchor on the parts' bounding box (see module docstring). The middle of a
    side ("the back middle") is the middle part of the line on that side when that line holds an
    odd number of parts, three or more."""
    if not points:  # (a corner: only parts outside the middle third of both axes)
        return []
    if (horizontal is None) != (vertical is None):  # the middle of a side: of its line,
        axis: Literal["row", "column"] = "row" if vertical else "column"  # when it has one
        side = lines(points, axis)[0 if (vertical or horizontal) in ("top", "left") else -1]
        if len(side) >= 3 and len(side) % 2 == 1:  # part in the middle ("back middle" of three)
            return [sorted(side, key=lambda p: p.u if vertical else p.v)[len(side) // 2].id]
    au, av = anchor(points, horizontal, vertical)
    u0, v0 = min(p.u for p in points), min(p.v for p in points)
    cu, cv = (u0 + max(p.u for p in points)) / 2, (v0 + max(p.v for p in points)) / 2
    # an empty corner of an L-shaped layout, or the middle of a side, is no corner's part
    su, sv = (max(p.u for p in points) - u0) / 6, (max(p.v for p in points) - v0) / 6
    inside = [p for p in points  # (the middle of a side: only parts in that side's third)
              if (horizontal is None or (p.u - cu) * (1 if horizontal == "right" else -1) >= su)
              and (vertical is None or (p.v - cv) * (1 if vertical == "bottom" else -1) >= sv)]
    return _best([(math.hypot(p.u - au, p.v - av), p.id) for p in inside], margin)


def nearest_to_anchor(points: Sequence[Point], horizontal: str | None, vertical: str | None,
                      n: int) -> list[int]:
    """The ``n`` parts nearest the :func:`anchor` ("the two in the middle"), or none when the
    ``n``-th and the next are level (within ``TOL_PX``)."""
    if not points or n <= 0 or n > len(points):
        return []
    au, av = anchor(points, horizontal, vertical)
    ranked = sorted(points, key=lambda p: math.hypot(p.u - au, p.v - av))
    dist = [math.hypot(p.u - au, p.v - av) for p in ranked]
    if n < len(ranked) and dist[n] - dist[n - 1] <= TOL_PX:
        return []
    return [p.id for p in ranked[:n]]


def lines(points: Sequence[Point], axis: Literal["row", "column"],
          gap: float = LINE_GAP_PX) -> list[list[Point]]:
    """Rows (top to bottom) or columns (left to right): clusters split where the gap > ``gap``."""
    key = (lambda p: p.v) if axis == "row" else (lambda p: p.u)
    out: list[list[Point]] = []
    for p in sorted(points, key=key):
        if out and key(p) - key(out[-1][-1]) <= gap:
            out[-1].append(p)
        else:
            out.append([p])
    return out


_D = 0.5 ** 0.5
DIRECTIONS: dict[str, tuple[float, float]] = {
    "right": (1.0, 0.0), "left": (-1.0, 0.0), "above": (0.0, -1.0), "below": (0.0, 1.0),
    "top": (0.0, -1.0), "bottom": (0.0, 1.0),
    "aboveleft": (-_D, -_D), "aboveright": (_D, -_D), "belowleft": (-_D, _D),
    "belowright": (_D, _D),
}
"""Unit vectors in the overlay (``u`` right, ``v`` down) of every direction the words name:
sides, relations and the diagonal relations ("above and to the left of")."""


def relation(points: Sequence[Point], ref: Point, direction: str, tol: float = TOL_PX,
             margin: float = MARGIN_PX) -> list[int]:
    """The part right of / left of / above / below ``ref`` (see the module docstring)."""
    du, dv = DIRECTIONS[direction]
    cone: list[tuple[float, int]] = []
    half: list[tuple[float, int]] = []
    for p in points:
        if p.id == ref.id:
            continue
        along = (p.u - ref.u) * du + (p.v - ref.v) * dv
        across = abs((p.u - ref.u) * dv - (p.v - ref.v) * du)
        if along <= tol:
            continue
        if du and dv and ((p.u - ref.u) * du <= tol * abs(du)
                          or (p.v - ref.v) * dv <= tol * abs(dv)):
            continue  # a diagonal ("below and to the left of") needs both: below and left
        score = along + 2.0 * across
        half.append((score, p.id))
        if across <= along:
            cone.append((score, p.id))
    return _best(cone or half, margin)


def group(points: Sequence[Point], side: str, k: int, tol: float = TOL_PX) -> list[int]:
    """The ``k`` parts nearest ``side`` ("the three on the left"), or none when there are fewer
    than ``k`` or the ``k``-th and the next are within ``tol`` along that axis (no gap sets the
    group apart)."""
    if k < 1 or k > len(points):
        return []
    order = sorted(points, key=lambda p: -_coord(p, side))
    if k < len(order) and _coord(order[k - 1], side) - _coord(order[k], side) <= tol:
        return []
    return [p.id for p in order[:k]]


ISOLATION_RATIO = 1.5
"""How much farther the lone part's nearest neighbour must be than any other part's."""


def isolated(points: Sequence[Point], margin: float = MARGIN_PX) -> list[int]:
    """The part by itself: with :math:`d_i = \\min_{j \\ne i} \\lVert p_i - p_j \\rVert`, the
    part of largest :math:`d_i`, and with it every part whose :math:`d_i` is within ``margin`` or
    :data:`ISOLATION_RATIO` of it (then the place is ambiguous: no part stands clearly apart)."""
    if len(points) < 3:
        return [p.id for p in points]  # one part is trivially alone; two are alone together
    d = {p.id: min(math.hypot(p.u - q.u, p.v - q.v) for q in points if q.id != p.id)
         for p in points}
    best = max(d.values())
    return sorted(i for i, di in d.items() if best - di <= margin or di * ISOLATION_RATIO > best)


def nearest(points: Sequence[Point], ref: Point, margin: float = MARGIN_PX) -> list[int]:
    return _best([(math.hypot(p.u - ref.u, p.v - ref.v), p.id) for p in points if p.id != ref.id],
                 margin)


def opposite(points: Sequence[Point], ref: Point, tol: float = TOL_PX,
             margin: float = MARGIN_PX) -> list[int]:
    """The part diagonally opposite ``ref``: nearest ``2 c - ref``, the reflection of ``ref``
    through the centroid ``c`` of all the points, among the parts more than ``tol`` beyond ``c``
    on the other side on both axes (``ref`` itself more than ``tol`` off ``c`` on both: a row or
    a column has no diagonal)."""
    if len(points) < 2:
        return []
    cu = sum(p.u for p in points) / len(points)
    cv = sum(p.v for p in points) / len(points)
    if abs(ref.u - cu) <= tol or abs(ref.v - cv) <= tol:
        return []
    tu, tv = 2 * cu - ref.u, 2 * cv - ref.v
    return _best([(math.hypot(p.u - tu, p.v - tv), p.id) for p in points
                  if p.id != ref.id and (p.u - cu) * (ref.u - cu) < -tol * abs(ref.u - cu)
                  and (p.v - cv) * (ref.v - cv) < -tol * abs(ref.v - cv)], margin)


def between(points: Sequence[Point], a: Point, b: Point, margin: float = MARGIN_PX) -> list[int]:
    du, dv = b.u - a.u, b.v - a.v
    length2 = du * du + dv * dv
    if length2 == 0:
        return []
    scored = []
    for p in points:
        if p.id in (a.id, b.id):
            continue
        t = ((p.u - a.u) * du + (p.v - a.v) * dv) / length2
        if not 0.1 < t < 0.9:
            continue
        off = abs((p.u - a.u) * dv - (p.v - a.v) * du) / math.sqrt(length2)
        if off <= 0.6 * math.sqrt(length2):
            scored.append((off, p.id))
    return _best(scored, margin)


def by_size(points: Sequence[Point], largest: bool, k: int = 1, tol: float = AREA_TOL) -> list[int]:
    """The k-th biggest (or smallest) image area; areas within ``tol`` (relative) tie."""
    if k < 1 or k > len(points):
        return []
    order = sorted(points, key=lambda p: -p.area if largest else p.area)
    target = order[k - 1].area
    return [p.id for p in order if abs(p.area - target) <= tol * max(target, 1.0)]


def singled_out(points: Sequence[Point], tol: float = TOL_PX,
                margin: float = MARGIN_PX) -> dict[int, list[str]]:
    """Every location phrase that picks out exactly one detection, by detection id.

    The same selectors the grounder resolves, run forwards: ``extreme`` ("leftmost"), ``ranked``
    from each side ("2nd from right"), ``anchored`` corners ("top-left corner") and the middle,
    ``lines`` ("left in top row"), ``by_size`` ("largest"), and, relative to each other detection
    ``#r``, ``relation`` ("above #r"), ``nearest`` ("next to #r") and ``between``
    ("between #a and #b"). A phrase is listed only when its selector returns a single id, so the
    list is a lookup table from what an operator may say to the detection meant.
    """
    out: dict[int, list[str]] = {p.id: [] for p in points}
    n = len(points)

    def add(ids: list[int], place: places.Place) -> None:
        if len(ids) == 1:
            out[ids[0]].append(places.text(place))

    if n < 2:
        return out
    for side in Side:
        add(extreme(points, side.value, tol), (Extreme(side),))
    for side in Side:
        for k in range(2, n):
            add(ranked(points, side.value, k, tol), (Ordinal(k, side),))
    if n >= 3:
        for v in ("top", "bottom"):
            for h in ("left", "right"):
                add(anchored(points, h, v, margin), (Region(h, v),))
        add(anchored(points, None, None, margin), (Region(None, None),))
    rows = lines(points, "row")
    if len(rows) >= 2:
        names = ["top"] + ["middle"] * (len(rows) - 2) + ["bottom"]
        for rname, row in zip(names, rows, strict=True):
            if len(row) >= 2:
                for h in (Side.LEFT, Side.RIGHT):
                    add(extreme(row, h.value, tol), (RowMember("row", rname), Extreme(h)))
    add(by_size(points, True), (Superlative(True),))
    add(by_size(points, False), (Superlative(False),))
    for ref in points:
        for kind in places.LISTED_RELATIONS:
            if kind is RelationKind.NEAR:
                ids = nearest(points, ref, margin)
            else:
                ids = relation(points, ref, kind.removesuffix("of"), tol, margin)
            add(ids, (Relation(kind, (ref.id,)),))
    for i, a in enumerate(points):
        for b in points[i + 1:]:
            add(between(points, a, b, margin), (Relation(RelationKind.BETWEEN, (a.id, b.id)),))
    return out
