"""Steps said by their place in the order rather than in a list: "pin last, gear 2nd", "start
with the small pin; the big gear goes last".

:func:`positions_clash` finds two clauses that claim one step (asked); :func:`between_ends` puts
the one named part no step was said for between the two ends said. An order said only as
constraints ("start with A. B goes before C. D comes right after A.") is the one order of the
named parts that keeps them all (:func:`constraints`, :func:`solved`); none or several is asked.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable

from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.language import Mention
from covillm.grounding.locator import Locator
from covillm.grounding.mentions import NOUNS
from covillm.grounding.parse import Clause
from covillm.grounding.segment import SENTENCE as _SENTENCE
from covillm.grounding.vocabulary import PluralNoun


def between_ends(seq: list[tuple[Clause, Mention | Locator]], instructed: list[str],
                 rest: list[str]) -> tuple[list[str], list[Issue]]:
    """ "Start with the small pin; the big gear goes last", with one more part named: the steps
    said are the two ends, so that part goes between them. With several more parts named, which
    order they take between the ends is asked; with none, the order stands."""
    if not rest:
        return instructed, []
    if len(rest) > 1:
        return instructed, [Issue(IssueCode.AMBIGUOUS_ORDER, f"You said what comes first and "
                                  f"last; in which order do the {' and the '.join(rest)} go "
                                  "between them?")]
    head = sum(c.position == "first" for c, _ in seq)
    return [*instructed[:head], *rest, *instructed[head:]], []


def positions_clash(items: list[tuple[Clause, Mention | Locator]]) -> bool:
    """Whether two clauses claim one step: "pin last, gear 2nd" with two parts, "A first ...
    B 1st", or one rank said twice."""
    n = len(items)
    claims: dict[int, set[int]] = {}
    for c, _ in items:
        if any(isinstance(t, PluralNoun) for t in c.tokens):
            continue  # "gears first, the bigger gear first": the group's start, then within it
        pos = c.position
        slot = {"first": 1, "last": n}.get(pos) if isinstance(pos, str) else pos
        if slot is not None:
            claims.setdefault(slot, set()).add(id(c))
    return any(len(cs) > 1 for cs in claims.values())


Constraint = tuple[str, str, bool]
"""``(x, y, next)``: part ``x`` goes before part ``y`` (right before it when ``next``)."""


def constraints(clauses: list[tuple[Clause, str]],
                name_of: Callable[[Mention], str | None]) -> list[Constraint]:
    """The before/after constraints between two named parts ("the pin has to go in before the
    gear", "the big rect pin comes right after the small circular pin", and, across a sentence's
    clauses, "the medium circular pin, right of the gear, goes right after the gear")."""
    out: list[Constraint] = []
    subject: Mention | None = None
    for c, opener in clauses:
        if opener in _SENTENCE:
            subject = None
        word = next((t for t in c.tokens if t in ("before", "after")), None)
        names = [m for m in c.mentions if not m.is_anaphor]
        if word is not None and names and c.tokens[0] != word:  # ("…, after B" opening a
            i = c.tokens.index(word)  # clause is read by the order itself: order._order)
            said_before = any(t in NOUNS for t in c.tokens[:i])
            x, y = (names[0], names[1]) if len(names) == 2 and said_before else (
                (subject, names[0]) if len(names) == 1 and not said_before else (None, None))
            if len(names) == 1 and c.tokens[i + 1:i + 2] in (["it"], ["that"], ["this"]):
                x, y = names[0], subject  # "after it the gear": the gear after the part before
            nx, ny = (name_of(x) if x else None), (name_of(y) if y else None)
            if nx and ny and nx != ny:
                nxt = "immediately" in c.tokens
                out.append((nx, ny, nxt) if word == "before" else (ny, nx, nxt))
        if c.mentions and word is None:
            subject = c.mentions[-1]
    return out


def keeps(order: list[str], said: list[Constraint]) -> bool:
    """Whether ``order`` keeps every constraint whose two parts it holds."""
    for x, y, nxt in said:
        if x in order and y in order:
            i, j = order.index(x), order.index(y)
            if not (i < j and (not nxt or j == i + 1)):
                return False
    return True


def solved(parts: list[str], said: list[Constraint], first: set[str], last: set[str]
           ) -> list[list[str]]:
    """Every order of ``parts`` that keeps the constraints and puts ``first`` first and ``last``
    last (at most two are returned: one means the words fix the order)."""
    out: list[list[str]] = []
    for order in itertools.permutations(parts):
        o = list(order)
        if (first and o[0] not in first) or (last and o[-1] not in last) or not keeps(o, said):
            continue
        out.append(o)
        if len(out) > 1:
            break
    return out


def by_constraints(clauses: list[tuple[Clause, str]], seq: list[tuple[Clause, Mention | Locator]],
                   instructed: list[str], assign: dict[str, int],
                   name_of: Callable[[Mention], str | None]
                   ) -> tuple[list[str], list[Issue], set[str]]:
    """The order read, or, when it breaks a before/after constraint and the words give no
    sequence of their own ("then", numbered steps), the one order of the instructed and
    constrained parts that keeps every constraint and the first/last said. The last value names
    the parts of constraints the order keeps (a constraint names its parts again: "A and B. A
    goes in before B." is no repeated step)."""
    said = constraints(clauses, name_of)
    named = {n for x, y, _ in said for n in (x, y)}
    ends = {p: {n for c, it in seq if c.position == p and isinstance(it, Mention)
                and (n := name_of(it))} for p in ("first", "last")}
    first, last = ends["first"], ends["last"]
    if not said or not instructed:
        return instructed, [], set()
    if keeps(instructed, said) and (not first or instructed[0] in first) and (
            not last or instructed[-1] in last):
        return instructed, [], named
    if any(o == "then" or isinstance(c.position, int) or c.list_marker is not None
           for c, o in clauses):
        return instructed, [], set()
    parts = list(dict.fromkeys([*instructed, *(n for x, y, _ in said for n in (x, y)
                                               if n in assign)]))
    orders = solved(parts, said, first, last)
    if len(orders) == 1:
        return orders[0], [], named
    asked = Issue(IssueCode.AMBIGUOUS_ORDER, "The steps you gave fit "
                  f"{'no order' if not orders else 'more than one order'} of the "
                  f"{', the '.join(parts)}. In which order should I assemble them?")
    return instructed, [asked], set()
