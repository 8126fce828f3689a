"""Lines and groups said of several parts at once: "the two on the left", "the pair at the
back", "bottom row: A on the left, B on the right".

A group said by one side and a count is the ``k`` parts nearest that side
(:class:`~covillm.grounding.language.Group`); said by one side alone, it is the line (row or
column) on that side. A side said in a clause after a line's heading runs along that line
(:func:`along`).
"""

from __future__ import annotations

from covillm.grounding import spatial
from covillm.grounding.ellipsis import QUANTIFIERS
from covillm.grounding.language import Mention
from covillm.grounding.locator import Locator
from covillm.grounding.mentions import NOUNS, SHAPES, plural_name_at
from covillm.grounding.parse import Clause
from covillm.grounding.segment import SENTENCE
from covillm.grounding.vocabulary import GROUP_COUNTS, PluralNoun


def along(loc: Locator, line: Locator | tuple[str, str | int] | None) -> bool:
    """Whether ``loc`` is only a side along ``line`` ("on the right" along a row): the one place
    an "and" clause may take its line from the clause before it."""
    axis = (line.line if isinstance(line, Locator) else line) or ("", "")
    only = (loc.id is None and loc.ordinal is None and loc.relation is None and loc.size is None
            and not loc.remaining)
    middle = loc.h == "middle" and loc.v == "middle"  # "the middle one": the line's middle
    if axis[0] == "row":
        return only and (middle or (loc.h in ("left", "right") and loc.v is None))
    if axis[0] == "column":
        return only and (middle or (loc.v in ("top", "bottom") and loc.h is None))
    return False




def group_count(c: Clause) -> int | None:
    """How many parts a clause says a group holds ("the two on the left" → 2), if it says."""
    return next((GROUP_COUNTS[t] for t in c.tokens if t in GROUP_COUNTS), None)


def group_scope(c: Clause, line: tuple[str, str]) -> Locator:
    """The place of a group a clause names by one side ("the two on the left", "the pair at the
    back"): with a count, the ``k`` parts nearest that side (:class:`~.language.Group`), else the
    line on that side."""
    k = group_count(c)
    words = list(c.locator.words)
    if k is None:
        return Locator(words=words, line=line)
    return Locator(words=words, group=(line[1], k))


def group_line(c: Clause) -> tuple[str, str] | None:
    """The row or column a clause names as a group by one side only: "the two parts in the
    back" (the top row), "the two on the left", "the left-hand pair" (the left column); a
    counted group in the middle ("the two in the middle") is ``("group", "middle")``."""
    loc = c.locator
    if loc.id is not None or loc.ordinal or loc.line or loc.relation or loc.size or loc.remaining:
        return None
    if not (c.asides or any(t in GROUP_COUNTS for t in c.tokens)):
        return None
    if "middle" in (loc.h, loc.v) and {loc.h, loc.v} <= {None, "middle"}:
        return ("group", "middle") if group_count(c) else None  # "the two in the middle"
    if loc.v in ("top", "bottom") and loc.h is None:
        return ("row", loc.v)
    if loc.h in ("left", "right") and loc.v is None:
        return ("column", loc.h)
    return None


def side_scope(c: Clause, nxt: tuple[Clause, str] | None) -> tuple[str, str] | None:
    """ "On the right-hand side, the small gear is the one at the back": a clause that says one
    side only, then (after a comma) a clause that names a part with a place of its own across
    that side: the line on that side, for that place (``None`` when it is not such a pair)."""
    loc = c.locator
    if (nxt is None or nxt[1] != "," or c.mentions or c.instr or not nxt[0].mentions
            or group_count(c) is not None):  # "the pair on the right, ...": a counted group
        return None
    if loc.id is not None or loc.ordinal or loc.line or loc.relation or loc.size or loc.remaining:
        return None
    there = nxt[0].locator
    if loc.h in ("left", "right") and loc.v is None and there.v in ("top", "bottom") and (
            there.h is None and there.line is None):
        return ("column", loc.h)
    if loc.v in ("top", "bottom") and loc.h is None and there.h in ("left", "right") and (
            there.v is None and there.line is None):
        return ("row", loc.v)
    return None


_GROUP_HEAD = QUANTIFIERS | NOUNS | SHAPES | {"the", "only", "of", "these", "those", ":"}
"""The words of a counted kind said as a heading ("both gears", "the three round pins only")."""


def id_headed(clauses: list[tuple[Clause, str]]) -> set[int]:
    """Clauses that are only a counted kind ("both gears", "the three round pins only") heading
    names that each carry an overlay id ("both gears, big gear at 4 then small gear at 2"): read.
    Without ids the head would scope the places after it, which is not read: asked instead."""
    out: set[int] = set()
    for i, (c, _) in enumerate(clauses):
        if not (set(c.tokens) <= _GROUP_HEAD and set(c.tokens) & QUANTIFIERS):
            continue
        rest: list[Clause] = []
        for d, o in clauses[i + 1:]:
            if o in SENTENCE:
                break
            rest.append(d)
        named = [d for d in rest if any(m.noun in NOUNS for m in d.mentions)
                 and not (d.position is not None and d.locator.empty)]  # ("bigger first")
        if named and all(d.locator.id is not None for d in named):
            out.add(id(c))
    return out


def counted_group(c: Clause, points: list[spatial.Point], n: int, tol: float
                  ) -> list[spatial.Point] | None:
    """The ``n`` parts a clause introduces by a kind, a count and one side ("there is a row of
    three rectangular pins along the front", "three gears at the back"): the ``n`` parts nearest
    that side, set apart by a gap (:func:`~covillm.grounding.spatial.group`), when the count said
    is ``n``; else ``None``. A listing after it ("from left to right they are small, medium and
    big") runs over that group only."""
    loc = c.locator
    line = group_line(c) or (loc.line if loc.line is not None and len(loc.selectors) == 1
                             else None)  # ("along the front": the front row, read before)
    if (line is None or line[1] not in ("left", "right", "top", "bottom")
            or group_count(c) != n or not c.mentions
            or any(m.size is not None for m in c.mentions)):
        return None
    ids = spatial.group(points, str(line[1]), n, tol)
    return [p for p in points if p.id in ids] or None


def shared_count(c: Clause, m: Mention, name: str | None) -> int | None:
    """How many parts a clause gives one full name ("the two on the left are small gears",
    "there are two small gears at the back"): the count said, when the name has its size and
    every noun of its kind in the clause is in the plural; else ``None``."""
    if name is None or m.size is None or m.noun not in NOUNS or {"is", ":"} & set(c.tokens):
        return None  # ("all three gears: the small one is top left": a kind heads its parts)
    said = [t for t in c.tokens if t == m.noun]
    name_words = [w for w in (m.size, m.shape, m.noun) if w]
    plural_name = any(plural_name_at(c.tokens, i) == name_words  # the name itself, "small
                      for i in range(len(c.tokens)))  # gears"
    k = group_count(c)
    return k if plural_name and all(isinstance(t, PluralNoun) for t in said) and k else None
