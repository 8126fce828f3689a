"""A listing that starts at one end and goes on by name only: "top row first: the big gear far
left, then the small round pin, then the medium rect pin on the end".

When an instruction's item is placed at an extreme of a row, a column or the whole layout, and
the items right after it have no place of their own, the operator is walking along that line
from that end. If the walk names exactly as many parts as the line holds, item ``j`` of the walk
is the part of rank ``j`` from that end (ranks of the line's points sorted by ``u`` or ``v``, with
no two within ``tol`` pixels: level parts leave the walk unplaced, and the usual question
follows). Anything else (fewer names, more names, a place of their own) adds nothing.
"""

from __future__ import annotations

import itertools

from covillm.grounding import spatial
from covillm.grounding.language import Extreme, Mention, RowMember
from covillm.grounding.locator import Locator
from covillm.grounding.parse import Clause
from covillm.grounding.resolve import Fact, line_of


def continued(items: list[tuple[Clause, Mention | Locator]], facts: list[Fact],
              points: list[spatial.Point], k: int, tol: float) -> list[Fact]:
    """Facts for the unplaced items that continue a walk from an end (module docstring)."""
    mine = {id(f.mention): f for f in facts if f.msg == k}
    for i, (_, it) in enumerate(items):
        start = mine.get(id(it)) if isinstance(it, Mention) else None
        if start is None:
            continue
        sels = start.locator.selectors
        ends = [s for s in sels if isinstance(s, Extreme)]
        rows = [s for s in sels if isinstance(s, RowMember)]
        if len(ends) != 1 or len(sels) != len(ends) + len(rows) or len(rows) > 1:
            continue
        walk: list[Mention] = []
        named = {it.text}
        for _, nxt in items[i + 1:]:
            if (not isinstance(nxt, Mention) or id(nxt) in mine or nxt.noun is None
                    or nxt.size is None or nxt.text in named):
                break  # a walk names new parts in full ("then the medium gear" again is none)
            walk.append(nxt)
            named.add(nxt.text)
        side = ends[0].side
        along = "u" if side.value in ("left", "right") else "v"
        if not walk or (rows and (rows[0].axis == "row") != (along == "u")):
            continue
        group = line_of(points, rows[0]) if rows else points
        if group is None or len(group) != len(walk) + 1:
            continue
        sign = 1.0 if side.value in ("left", "top") else -1.0
        order = sorted(group, key=lambda p: sign * getattr(p, along))
        if any(abs(getattr(b, along) - getattr(a, along)) <= tol
               for a, b in itertools.pairwise(order)):
            continue
        return [Fact(m, Locator(words=[f"{spatial.ordinal(r)} from the {side.value}"], id=p.id), k)
                for r, (m, p) in enumerate(zip(walk, order[1:], strict=True), start=2)]
    return []
