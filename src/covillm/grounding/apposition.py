"""One part described in several comma-separated pieces around its overlay number.

An operator who reads the numbers off the overlay often says a part's number, its name and its
place as a row of appositions: "the leftmost one, number 1, the big gear, first", "then the small
gear, that's number 3, the one furthest back", "Number 3, the big gear, the gear in the middle
towards the front". Each piece alone is a clause of its own (a place, an id, a name, an order
word). The id ties them to one part, so the pieces between two non-comma breaks that hold exactly
one id and one part's name (said once or several times, in words that agree) are one clause:
its name, its id, every place said (which must then agree with the id: see
:meth:`~covillm.grounding.resolve.Resolving._locate`), and its step.

A row that names two parts, two ids, a part the words disagree on ("the gear, number 2, the pin"),
or a piece that is more than a description (a verb, a new step with "and" or "then", a negation,
a list marker) is left to the pairwise joins of :mod:`covillm.grounding.joins`.
"""

from __future__ import annotations

import dataclasses

from covillm.grounding.clause_kinds import merge_mentions
from covillm.grounding.language import Mention
from covillm.grounding.parse import Clause
from covillm.grounding.vocabulary import VERBS

_SAYING = (["that", "is"], ["it", "is"], ["which", "is"], ["this", "is"], ["that", "one"])
"""How a piece after a comma may start and still only describe: "that's number 3"."""

_POLITE = frozenset({"please"})


def _piece(c: Clause) -> bool:
    """Whether ``c`` (said after a comma) only describes the part of the row, or gives its
    step ("…, first")."""
    if (c.position is not None and not c.mentions and c.locator.empty and len(c.tokens) <= 2
            and not set(c.tokens) & (VERBS - _POLITE)):
        return True
    if (c.instr or c.negated or c.place_negated or c.list_marker is not None or c.asides
            or c.unknown_words or len(c.mentions) > 1 or c.tokens[0] in ("and", "then")):
        return False
    if set(c.tokens) & (VERBS - _POLITE):
        return False
    return not c.linker or c.tokens[:2] in _SAYING


def _rows(clauses: list[tuple[Clause, str]]) -> list[list[Clause]]:
    """Runs of clauses joined by commas: the first may be anything, the rest pieces."""
    rows: list[list[Clause]] = []
    for c, opener in clauses:
        if rows and opener == "," and _piece(c):
            rows[-1].append(c)
        else:
            rows.append([c])
    return rows


def join_apposed(clauses: list[tuple[Clause, str]], listed: set[int]) -> None:
    """Make each row of pieces around one id one clause (module docstring), in place: the first
    clause of the row holds it all and the others leave the message's clauses."""
    gone: set[int] = set()
    for row in _rows(clauses):
        if len(row) < 2 or any(id(c) in listed for c in row):
            continue
        head = row[0]
        if head.negated or len(head.mentions) > 1 or head.asides or head.list_marker is not None:
            continue
        ids = {c.locator.id for c in row if c.locator.id is not None}
        if len(ids) != 1 or sum(c.locator.id is not None for c in row) != 1:
            continue
        said = [m for c in row for m in c.mentions]
        if not said or any(m.unknown for m in said):
            continue
        name: Mention | None = said[0]
        for m in said[1:]:
            name = merge_mentions(name, m) if name is not None else None
        if name is None:
            continue
        locator = head.locator
        for c in row[1:]:
            locator = locator.refined_by(c.locator)
        position = next((c.position for c in row if c.position is not None), None)
        joined = dataclasses.replace(
            head, tokens=[t for i, c in enumerate(row) for t in ([","] if i else []) + c.tokens],
            mentions=[name], locator=locator, instr=any(c.instr for c in row),
            position=position, ranks=tuple(r for c in row for r in c.ranks),
            numbers=[n for c in row for n in c.numbers], last=name,
            sort=next((c.sort for c in row if c.sort is not None), None))
        for f in dataclasses.fields(head):
            setattr(head, f.name, getattr(joined, f.name))
        gone.update(id(c) for c in row[1:])
    clauses[:] = [(c, opener) for c, opener in clauses if id(c) not in gone]
