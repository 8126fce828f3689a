"""One resolver: locators → detection ids over the spatial facts, and facts → assignments.

Absolute cues (ids, sides, corners, ordinals, rows, size ranks) resolve at once; relations wait
until their reference part is placed (:meth:`Resolving.locate_all` iterates to a fixed point).
Later messages supersede earlier facts about the same part or detection; what remains must be
one-to-one, else both sides of a clash stay unassigned (a contradiction).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from covillm.grounding import clock, spatial
from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.language import (
    PICKS,
    Central,
    Clock,
    Clustered,
    ExplicitId,
    Extreme,
    Group,
    Isolated,
    Mention,
    Ordinal,
    Region,
    Relation,
    RelationKind,
    Remaining,
    RowMember,
    Selector,
    Superlative,
)
from covillm.grounding.locator import Locator
from covillm.grounding.mentions import NOUNS
from covillm.grounding.questions import join_ids


@dataclass
class Fact:
    """A classification fact: ``mention`` lies where ``locator`` says (message index ``msg``)."""

    mention: Mention
    locator: Locator
    msg: int
    component: str | None = None
    ids: list[int] | None = None
    pending: str | None = None
    several: int = 0
    """How many parts the words give this one name ("the two on the left are small gears": 2);
    0 for one part. Such a fact assigns no part: it tells which parts share the name
    (:func:`sharing`), and a place said later for that name picks among them."""


def sharing(facts: list[Fact]) -> dict[str, set[int]]:
    """name → the parts the words give that name together, from facts about several parts whose
    place holds as many parts as were said."""
    return {f.component: set(f.ids) for f in facts
            if f.several and f.component and f.ids and len(f.ids) == f.several}



def completed(m: Mention, facts: list[Fact], k: int) -> Fact | None:
    """The one fact of message ``k`` that placed a part by its kind alone (no size) which the
    fuller name ``m`` fits ("the gear" → "the small gear")."""
    if m.size is None or m.noun not in NOUNS:
        return None
    fits = [f for f in facts if f.msg == k and f.mention.size is None and f.mention.noun == m.noun
            and f.mention.shape in (None, m.shape) and not f.mention.unknown]
    return fits[0] if len(fits) == 1 else None


Resolver = Callable[[Mention], tuple[str | None, Issue | None]]


class Resolving:
    """The resolving steps of :class:`~covillm.grounding.grounder.Grounder`."""

    tol: float
    margin: float
    centre: tuple[float, float] | None = None  # the image's centre, for "centre of the picture"
    shared: Mapping[str, set[int]] = MappingProxyType({})  # name → the parts said to share it
    # (set per call, on the call's copy: :func:`sharing`)
    correcting: frozenset[int] = frozenset()  # messages that say they correct ("oops", "actually")

    def _locate_all(self, facts: list[Fact], points: list[spatial.Point],
                    by_id: dict[int, spatial.Point], resolve: Resolver) -> None:
        fact_issue: dict[int, Issue] = {}
        for f in facts:  # the parts that share a name first: places said for it pick among them
            if f.several and f.component is not None and f.ids is None:
                f.ids, _problem = self._locate(f, points, by_id, {}, resolve)
        for _ in range(len(facts) + 1):
            changed = False
            assign = self._merge(facts, issues_out=None)
            self.shared = sharing(facts)  # (self is this call's copy)
            for idx, f in enumerate(facts):
                if f.component is None or (f.ids is not None and len(f.ids) == 1):
                    continue
                ids, problem = self._locate(f, points, by_id, assign, resolve)
                if ids is None:
                    if problem:
                        fact_issue[idx] = problem
                    continue
                if problem:
                    fact_issue[idx] = problem
                else:
                    fact_issue.pop(idx, None)
                if ids != f.ids:
                    f.ids = ids
                    changed = True
            if not changed:
                break
        for f in facts:  # two places said for one part: where both fit ("the part closest to
            # the gear is the pin; it's the one just above the gear")
            if f.component is None or not f.ids or len(f.ids) < 2 or f.several:
                continue
            sure = {g.ids[0] for g in facts if g is not f and g.component == f.component
                    and g.msg == f.msg and g.ids and len(g.ids) == 1 and not g.several}
            if len(sure) == 1 and sure <= set(f.ids):
                f.ids = sorted(sure)
        for idx, f in enumerate(facts):
            if f.component is None:
                continue
            if f.ids is None or (not f.ids and idx in fact_issue):
                iss = fact_issue.get(idx)
                if iss:
                    f.pending = iss.message
                continue
            if f.several and len(f.ids) != f.several:
                f.pending = (f"You said {f.several} parts are {f.component}s, but "
                             f"'{f.locator.text}' holds {len(f.ids)}. Which parts are they?")
            elif f.several:
                continue
            elif not f.ids:
                f.pending = (f"'{f.locator.text}' points at no part. "
                             f"Which part is the {f.component}?")
            elif len(f.ids) > 1:
                f.pending = (f"'{f.locator.text}' fits parts {join_ids(f.ids)} equally. "
                             f"Which one is the {f.component}?")

    def _superseded(self, facts: list[Fact]) -> set[int]:
        """Facts replaced by a later message about the same part or the same detection."""
        gone: set[int] = set()
        for i, f in enumerate(facts):
            for g in facts[i + 1:]:
                if g.msg <= f.msg:
                    continue
                same_part = g.component is not None and g.component == f.component
                same_det = (g.ids is not None and len(g.ids) == 1 and f.ids is not None
                            and len(f.ids) == 1 and g.ids == f.ids
                            and (g.component == f.component or g.msg in self.correcting))
                # (a later message naming a part's detection as another part corrects it only
                # when it says so: "oops, it's the small one"; else both claims are asked about)
                if same_part or same_det:
                    gone.add(i)
        return gone

    def _merge(self, facts: list[Fact], issues_out: list[Issue] | None) -> dict[str, int]:
        """component → detection from resolved facts; later messages override earlier ones.

        Within what remains, a part placed on two detections or a detection given two parts is a
        contradiction: both stay unassigned (and ``issues_out`` gets the question).
        """
        gone = self._superseded(facts)
        assign: dict[str, int] = {}
        owner: dict[int, str] = {}
        bad_parts: set[str] = set()
        bad_dets: set[int] = set()
        for i, f in enumerate(facts):
            if (i in gone or f.component is None or f.ids is None or len(f.ids) != 1
                    or f.several):
                continue
            d = f.ids[0]
            if f.component in assign and assign[f.component] != d:
                bad_parts.add(f.component)
                if issues_out is not None:
                    issues_out.append(Issue(
                        IssueCode.CONTRADICTION,
                        f"You placed the {f.component} on both part {assign[f.component]} and "
                        f"part {d}, and the board holds one {f.component}. Which one is it?"))
                continue
            if d in owner and owner[d] != f.component:
                bad_dets.add(d)
                if issues_out is not None:
                    issues_out.append(Issue(
                        IssueCode.CONTRADICTION,
                        f"Part {d} was named both the {owner[d]} and the {f.component}. "
                        f"Which is it?"))
                continue
            assign[f.component] = d
            owner[d] = f.component
        return {c: d for c, d in assign.items() if c not in bad_parts and d not in bad_dets}

    def _locate(self, f: Fact, points: list[spatial.Point], by_id: dict[int, spatial.Point],
                assign: dict[str, int], resolve: Resolver
                ) -> tuple[list[int] | None, Issue | None]:
        """Ids the fact's reference selects, or ``None`` while an anchor part is not yet placed.

        Row/column membership narrows the candidates; a directional relation followed by a pick
        ("the leftmost part right of the gear") narrows them to the half-plane beyond the anchor;
        otherwise the relation or the pick selects; :class:`~.language.Remaining` takes what no
        other part was given. An explicit id must agree with any other selector that resolved.
        """
        loc = f.locator
        sels = loc.selectors
        pick = next((s for s in sels if isinstance(s, PICKS)), None)
        spatial_pick = pick is not None and not isinstance(pick, Superlative)
        other: list[int] | None = None
        by_id_ids: list[int] | None = None
        sharers = self.shared.get(f.component or "") if not f.several else None
        cands = [p for p in points if sharers is None or p.id in sharers]
        constrained = sharers is not None  # "the two on the left are small gears ... the upper
        # small gear": a place said for a shared name picks among the parts that share it
        for sel in sels:
            if isinstance(sel, ExplicitId):
                if sel.id not in by_id:
                    return [], Issue(
                        IssueCode.NO_MATCH, f"There is no part {sel.id}; the parts are "
                        f"{join_ids(sorted(by_id))}. Which part is the {f.component}?")
                by_id_ids = [sel.id]
            elif isinstance(sel, RowMember):
                group = line_of(cands, sel)
                if group is None:
                    return [], None
                cands = group
                constrained = True
            elif isinstance(sel, Clustered):
                alone = spatial.isolated(cands, self.margin)
                cands = [p for p in cands if len(alone) != 1 or p.id != alone[0]]
                constrained = True
            elif isinstance(sel, Group | Central):
                members = (spatial.group(cands, sel.side, sel.k, self.tol)
                           if isinstance(sel, Group)
                           else spatial.nearest_to_anchor(cands, None, None, sel.k))
                cands = [p for p in cands if p.id in members]
                constrained = True
            elif isinstance(sel, Relation):
                refs: list[spatial.Point] = []
                for r in sel.anchors:
                    got = self._anchor(r, f, by_id, assign, resolve)
                    if not isinstance(got, spatial.Point):
                        return got
                    refs.append(got)
                ids: list[int] = []
                if sel.kind is RelationKind.BETWEEN:
                    ids = spatial.between(cands, refs[0], refs[1], self.margin)
                elif sel.kind is RelationKind.NEAR:
                    ids = spatial.nearest(cands, refs[0], self.margin)
                elif sel.kind is RelationKind.OPPOSITE:
                    ids = spatial.opposite(cands, refs[0], self.tol, self.margin)
                elif spatial_pick:
                    keep = _halfplane(cands, refs[0], sel.kind.removesuffix("of"), self.tol)
                    cands = [p for p in cands if p.id in keep]
                    constrained = True
                else:
                    ids = spatial.relation(cands, refs[0], sel.kind.removesuffix("of"), self.tol,
                                           self.margin)
                if not spatial_pick:
                    other = ids
            elif isinstance(sel, Remaining):
                taken = {d for c, d in assign.items() if c != f.component}
                cands = [p for p in cands if p.id not in taken]
                constrained = True
        if other is None and pick is not None:
            other = pick_ids(pick, cands, self.tol, self.margin, self.centre)
        elif other is None and constrained:
            other = [p.id for p in cands]
        if by_id_ids is not None:
            if other and by_id_ids[0] not in other:  # (a tie of other parts contradicts too)
                return [], Issue(
                    IssueCode.CONTRADICTION,
                    f"You said the {f.component} is part {by_id_ids[0]}, but '{loc.text}' is "
                    f"part {join_ids(other)}. Which part is the {f.component}?")
            return by_id_ids, None
        if other is None:
            return [], None
        return other, None

    def _anchor(self, r: Mention | int, f: Fact, by_id: dict[int, spatial.Point],
                assign: dict[str, int], resolve: Resolver
                ) -> spatial.Point | tuple[list[int] | None, Issue | None]:
        """The point a relation hangs on, or what :meth:`_locate` returns while it cannot."""
        if isinstance(r, int):
            if r not in by_id:
                return [], Issue(IssueCode.NO_MATCH, f"There is no part {r}.")
            return by_id[r]
        name, iss = resolve(r)
        if iss:
            return None, iss
        if name is None:
            return None, None
        if name == f.component:
            return None, Issue(IssueCode.UNRESOLVED_REFERENCE,
                               f"You placed the {name} relative to itself. Where is it?")
        if name not in assign:
            return None, Issue(
                IssueCode.UNRESOLVED_REFERENCE,
                f"You described the {f.component} as {f.locator.text}, but did not say where "
                f"the {name} is. Which part is the {name}?")
        return by_id[assign[name]]


def line_of(points: list[spatial.Point], sel: RowMember) -> list[spatial.Point] | None:
    """The row (top to bottom) or column (left to right) ``sel`` names, if there is one."""
    groups = spatial.lines(points, sel.axis)
    line = sel.line
    if isinstance(line, int):
        idx = line - 1 if line > 0 else len(groups) - 1
        return groups[idx] if 0 <= idx < len(groups) else None
    if line in ("top", "left"):
        return groups[0]
    if line in ("bottom", "right"):
        return groups[-1]
    return groups[len(groups) // 2] if len(groups) % 2 == 1 else None


def pick_ids(sel: Selector, cands: list[spatial.Point], tol: float, margin: float,
          centre: tuple[float, float] | None = None) -> list[int]:
    """The ids one pick selects among ``cands`` (see :mod:`covillm.grounding.spatial`)."""
    if isinstance(sel, Clock):
        return clock.at_hour(cands, sel.hour, centre or _middle(cands))
    if isinstance(sel, Region) and sel.picture and centre is not None:
        # the picture's middle: the nearest part, when it lies in the middle third of the
        # picture (an empty middle is no part's place)
        near = [p for p in cands if abs(p.u - centre[0]) <= centre[0] / 3 + tol
                and abs(p.v - centre[1]) <= centre[1] / 3 + tol]
        return spatial.nearest(near, spatial.Point(0, centre[0], centre[1], 0.0), margin)
    if isinstance(sel, Ordinal):
        return spatial.ranked(cands, sel.side, sel.k, tol)
    if isinstance(sel, Region):
        return spatial.anchored(cands, sel.horizontal, sel.vertical, margin)
    if isinstance(sel, Extreme):
        return spatial.extreme(cands, sel.side, tol)
    if isinstance(sel, Superlative):
        return spatial.by_size(cands, sel.largest, min(sel.k, len(cands)))
    if isinstance(sel, Isolated):
        return spatial.isolated(cands, margin)
    return [p.id for p in cands]


def _halfplane(points: list[spatial.Point], ref: spatial.Point, direction: str,
               tol: float) -> set[int]:
    du, dv = spatial.DIRECTIONS[direction]
    return {p.id for p in points
            if p.id != ref.id and (p.u - ref.u) * du + (p.v - ref.v) * dv > tol}


def only_part(points: list[spatial.Point], named: list[str], facts: list[Fact]) -> Fact | None:
    """ "There's just one thing there, it's the big rectangular pin": with one detection in view
    and one catalog part named in all the words, that detection is that part, said or not
    where (a fact of its own, unless a fact already places the part)."""
    if len(points) != 1 or len(named) != 1:
        return None
    if any(f.component == named[0] or (f.ids and len(f.ids) == 1) for f in facts):
        return None
    return Fact(Mention(), Locator(words=["the only part in view"], id=points[0].id), msg=0,
                component=named[0], ids=[points[0].id])


def _middle(points: list[spatial.Point]) -> tuple[float, float]:
    """The centre of the parts' bounding box (the picture's is used when it is known)."""
    return spatial.anchor(points, None, None)
