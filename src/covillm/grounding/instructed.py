"""The instructed parts: the ordered items of an instruction → component names.

A mention names its part; a locator the part placed there; "the other one" the part no other item
takes; a row or column its parts in the direction said for it; "the one below" the part a fact
placed by that relation. Used by :class:`~covillm.grounding.grounder.Grounder`.
"""

from __future__ import annotations

import itertools

from covillm.grounding import spatial
from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.ellipsis import QUANTIFIERS
from covillm.grounding.language import Extreme, Mention, Remaining, RowMember, Side, describe
from covillm.grounding.locator import Locator
from covillm.grounding.order import IN_ORDER, find_sort
from covillm.grounding.parse import Clause
from covillm.grounding.questions import ids_phrase
from covillm.grounding.reading import Reading
from covillm.grounding.resolve import Fact, Resolver, Resolving, line_of
from covillm.grounding.segment import SENTENCE
from covillm.grounding.vocabulary import NUMBER_WORDS, PluralNoun


class Instructing(Reading, Resolving):
    """The instruction step of :class:`~covillm.grounding.grounder.Grounder`."""

    def _instructed(self, seq: list[tuple[Clause, Mention | Locator]],
                    clauses: list[tuple[Clause, str]], points: list[spatial.Point],
                    by_id: dict[int, spatial.Point], assign: dict[str, int], full: list[str],
                    names_in_items: list[str], resolve: Resolver, issues: list[Issue],
                    facts: list[Fact], by_place: dict[int, str]
                    ) -> tuple[list[str], list[str]]:
        """The components the ordered items name, and those named twice.

        A mention names its part ("the pins", ambiguous, with a sort in its clause: every pin,
        sorted); a locator names the part placed there; "the other one"
        (:class:`~.language.Remaining`) the one detection no other item takes; a row or column
        (:class:`~.language.RowMember`) its parts in the direction said for it.
        """
        instructed: list[str] = []
        repeated: list[str] = []
        owner = {d: c for c, d in assign.items()}

        early: set[str] = set()  # parts a group placed ahead of their own item

        every: list[str] = []  # every item's part, in turn

        def add(name: str) -> None:
            every.append(name)
            if instructed and instructed[-1] == name:
                return  # "assemble it... assemble the big round pin": said again, one step
            if name in early:
                early.discard(name)
                return
            (repeated if name in instructed else instructed).append(name)

        for at, (c, it) in enumerate(seq):
            if isinstance(it, Mention) and c.place_negated:
                # "the gear that is not on the left": of the named parts of that kind, the one
                # that is not there
                there, _problem = self._locate(Fact(Mention(), c.locator, 0, component="?"),
                                               points, by_id, assign, resolve)
                rest = [n for n in full if self._fits(it, n) and n in assign
                        and assign[n] not in (there or [])]
                if there and len(rest) == 1:
                    add(rest[0])
                else:
                    issues.append(Issue(IssueCode.AMBIGUOUS_REFERENCE,
                                        f"Which part is '{' '.join(c.tokens)}'? Please name it."))
                continue
            if isinstance(it, Mention):
                item_name, iss = resolve(it)
                fits = [n for n in full if self._fits(it, n)]
                start = c.sort or _sort_said_after(c, clauses)
                if (iss is not None and iss.code is IssueCode.AMBIGUOUS_REFERENCE and start
                        and all(n in assign for n in fits)):
                    said = find_sort(" ".join(c.tokens)) or (start, start)  # "clockwise from …"
                    by_sort = self._sorted(fits, assign, by_id, said, issues)
                    items = [n for x, m in seq[at + 1:] if x is not c and isinstance(m, Mention)
                             for n in [resolve(m)[0]] if n in fits]
                    if sorted(items) == sorted(by_sort):
                        # "gears all three biggest first: big gear ..., then medium ..., then
                        # small ...": the group's items say its order; they must agree with it
                        if items != by_sort:
                            issues.append(Issue(IssueCode.AMBIGUOUS_ORDER, (
                                f"You said the {it.noun}s '{' '.join(c.tokens)}', but named them "
                                "in another order. In which order should I assemble them?")))
                        continue
                    for n in by_sort:
                        add(n)
                elif (iss is not None and iss.code is IssueCode.AMBIGUOUS_REFERENCE and fits
                      and all(n in assign for n in fits)
                      and (any(t in QUANTIFIERS or isinstance(t, PluralNoun) for t in c.tokens)
                           or _ranked_next(c, clauses))):
                    # "assemble the two gears, the small one first", "all the gears, big one
                    # first, then the medium, then the small": every gear named, each once, those
                    # with an item of their own in that item's place
                    own = {n for x, m in seq if x is not c and isinstance(m, Mention)
                           for n in [resolve(m)[0]] if n}
                    # "gears first, the bigger gear first": an item said after the group that
                    # puts its part first leads the group
                    lead = [n for x, m in seq[at + 1:] if x is not c and isinstance(m, Mention)
                            and x.position == "first" for n in [resolve(m)[0]]
                            if n in fits and n not in instructed]
                    for n in lead:
                        instructed.append(n)
                        early.add(n)
                    for n in sorted(fits, key=lambda n: self._mention_rank(n, facts)):
                        if n not in instructed and n not in own:
                            instructed.append(n)
                elif (iss is not None and iss.code is IssueCode.AMBIGUOUS_REFERENCE
                      and c.locator.selectors == (Remaining(),)
                      and len(rest := [n for n in fits if n in assign
                                       and n not in instructed]) == 1):
                    add(rest[0])  # "the pin on the right first and the other pin then"
                elif iss and id(it) in by_place:
                    add(by_place[id(it)])  # "do the peg on the left first"
                elif iss:
                    issues.append(iss)
                elif item_name:
                    add(item_name)
                continue
            sels = it.selectors
            if sels == (Remaining(),):
                # "the remaining one is X ... do the remaining one first": the same part
                called = {f.component for f in facts if f.component and f.ids
                          and len(f.ids) == 1 and f.locator.selectors == (Remaining(),)}
                if len(called) == 1:
                    add(called.pop())
                    continue
                taken = {assign[n] for n in [*instructed, *names_in_items] if n in assign}
                left = [p.id for p in points if p.id not in taken]
                name = owner.get(left[0]) if len(left) == 1 else None
                if name is None:
                    issues.append(Issue(
                        IssueCode.AMBIGUOUS_REFERENCE,
                        f"Which part is '{' '.join(c.tokens)}'? Please name it."))
                else:
                    add(name)
                continue
            told = _told_by_relation(c.tokens, facts)
            if told is not None:
                add(told)  # "... small circular pin below it. Start with the one below."
                continue
            if len(sels) == 1 and isinstance(sels[0], RowMember):
                for n in self._line_order(c, sels[0], clauses, points, owner, issues, facts):
                    add(n)
                continue
            ids, _problem = self._locate(Fact(Mention(), it, 0, component="?"), points,
                                         by_id, assign, resolve)
            if ids and len(ids) > 1 and not c.mentions:
                # "top middle is A, bottom middle is B. do the bottom one first": of the parts
                # level at that end, the one the operator named
                named = [d for d in ids if d in owner]
                ids = named if len(named) == 1 else ids
            det = ids[0] if ids and len(ids) == 1 else None
            name = owner.get(det) if det is not None else None
            if name is None:
                issues.append(Issue(
                    IssueCode.UNNAMED_LOCATION,
                    f"Which part is '{it.text}'? Tell me what it is "
                    f"(for example 'part {det or 1} is the small gear')."))
            else:
                add(name)
        if repeated and every == instructed * 2:
            repeated = []  # "pin then gear, wait, is that right, yeah, pin then gear": said again
        return instructed, repeated

    def _left_out(self, clauses: list[tuple[Clause, str]], points: list[spatial.Point],
                  by_id: dict[int, spatial.Point], assign: dict[str, int], resolve: Resolver
                  ) -> set[int]:
        """The ids an instruction leaves out: "everything except the gear", "all but the two in
        the middle" (the ``n`` parts nearest the place said, when a count is given)."""
        out: set[int] = set()
        for c, _ in clauses:
            if not c.tokens or c.tokens[0] != "except":
                continue
            for m in c.mentions:
                name, _iss = resolve(m)
                if name in assign:
                    out.add(assign[name])
                elif isinstance(m.noun, PluralNoun) or name is None:
                    # "everything except the pins": every named part of that kind
                    out.update(d for n, d in assign.items() if self._fits(m, n))
            if c.mentions or c.locator.empty or c.locator.remaining:
                continue  # "leave the other two": the parts no words named, never planned
            count = next((NUMBER_WORDS[t] for t in c.tokens if t in NUMBER_WORDS), None)
            loc = c.locator
            if count is not None and loc.relation is None and loc.id is None and (
                    loc.ordinal is None and loc.line is None):
                out.update(spatial.nearest_to_anchor(points, loc.h, loc.v, count))
                continue
            ids, _problem = self._locate(Fact(Mention(), loc, 0, component="?"), points,
                                         by_id, assign, resolve)
            if ids and len(ids) == 1:
                out.add(ids[0])
        return out

    def _line_order(self, c: Clause, sel: RowMember, clauses: list[tuple[Clause, str]],
                    points: list[spatial.Point], owner: dict[int, str], issues: list[Issue],
                    facts: list[Fact]) -> list[str]:
        """ "the bottom row first, right to left": the row's parts from the side said for it (in
        its clause or the clause right after), every one of them named; "do the top row, same
        order": in the order they were named."""
        group = line_of(points, sel)
        if group is None:
            issues.append(Issue(IssueCode.NO_MATCH, f"I see no {describe(sel)[4:]}."))
            return []
        start = c.sort
        at = next((i for i, (x, _) in enumerate(clauses) if x is c), None)
        said = [c, *(x for x, _ in (clauses[at + 1:at + 2] if at is not None else []))]
        if start is None and all(p.id in owner for p in group) and any(
                IN_ORDER.search(" ".join(x.tokens)) for x in said):
            return sorted((owner[p.id] for p in group),
                          key=lambda n: self._mention_rank(n, facts))
        for j in range(at + 1 if at is not None else len(clauses), len(clauses)):
            nxt, opener = clauses[j]
            if start is not None or (opener in SENTENCE and j > (at or 0) + 1):
                break
            if nxt.sort and not nxt.mentions and nxt.locator.empty and (
                    j == (at or 0) + 1 or any(t in ("each", "both", "all", "every", "always")
                                              for t in nxt.tokens)):
                start = nxt.sort  # "..., right to left" or "..., each from left to right"
            elif (j == (at or 0) + 1 and not nxt.mentions and nxt.position in ("first", "last")
                  and len(nxt.locator.selectors) == 1
                  and isinstance(end := nxt.locator.selectors[0], Extreme)):
                # "the two parts on the right, top one first": the line starts at that end
                start = (end.side if nxt.position == "first" else end.side.opposite).value
        axis = "u" if sel.axis == "row" else "v"
        if len(group) > 1 and (start not in _SIDES or Side(start).axis != axis):
            issues.append(Issue(
                IssueCode.AMBIGUOUS_ORDER,
                f"In which order should I assemble {describe(sel)}?"))
            return []
        if start is not None and len(group) > 1:
            sign = 1.0 if start in ("left", "top") else -1.0
            group = sorted(group, key=lambda p: sign * getattr(p, axis))
            vals = sorted(getattr(p, axis) for p in group)
            if any(b - a <= self.tol for a, b in itertools.pairwise(vals)):
                issues.append(Issue(
                    IssueCode.AMBIGUOUS_ORDER,
                    f"Two parts in {describe(sel)} are level. In which order should I "
                    "assemble them?"))
                return []
        names = [owner.get(p.id) for p in group]
        if any(n is None for n in names):
            missing = [p.id for p in group if p.id not in owner]
            issues.append(Issue(
                IssueCode.UNNAMED_LOCATION,
                f"Which parts are in {describe(sel)}? Tell me what {ids_phrase(missing)} "
                f"{'are' if len(missing) > 1 else 'is'}."))
            return []
        return [n for n in names if n is not None]

    def _bind_answers(self, bare: list[tuple[int, Locator]], facts: list[Fact],
                      points: list[spatial.Point], by_id: dict[int, spatial.Point],
                      order: list[str], unparsed: list[str], resolve: Resolver) -> None:
        """Bare answers ("part 4", said in a later message) bind to the first part of ``order``
        (the instructed parts, else every part named) not yet placed, or whose place failed; a
        bare place in the first message is words not understood (in place)."""
        bound = False
        for k, locator in bare:
            if k == 0:
                unparsed.append(locator.text)
                continue
            placed = self._merge(facts, None)
            failing = {f.component for f in facts if f.pending and f.component}
            target = next((n for n in order if n not in placed or n in failing), None)
            if target is None:
                unparsed.append(locator.text)
                continue
            fact = Fact(Mention(), locator, k, component=target)
            facts.append(fact)
            ids, problem = self._locate(fact, points, by_id, placed, resolve)
            fact.ids = ids
            bound = True
            if ids is None or len(ids) != 1:
                fact.pending = (problem.message if problem else
                                f"'{locator.text}' does not single out one part. "
                                f"Which part is the {target}?")
        if bound:  # relations may hang on a part the answer placed
            for f in facts:
                if f.pending and not (f.ids and len(f.ids) == 1) and f.mention.noun is not None:
                    f.pending, f.ids = None, None
            self._locate_all(facts, points, by_id, resolve)



_SIDES = frozenset(s.value for s in Side)


def _sort_said_after(c: Clause, clauses: list[tuple[Clause, str]]) -> str | None:
    """ "Assemble the gears, smallest first": a sort said on its own right after the clause, in
    the same sentence."""
    at = next((i for i, (x, _) in enumerate(clauses) if x is c), None)
    if at is None or at + 1 >= len(clauses):
        return None
    nxt, opener = clauses[at + 1]
    if opener in SENTENCE or nxt.mentions or not nxt.locator.empty:
        return None
    return nxt.sort


def _ranked_next(c: Clause, clauses: list[tuple[Clause, str]]) -> bool:
    """ "Assemble the pins, the rectangular one first": the clause right after a kind names
    one of that kind by "one" and gives it a place in the order."""
    at = next((i for i, (x, _) in enumerate(clauses) if x is c), None)
    if at is None or at + 1 >= len(clauses):
        return False
    nxt, opener = clauses[at + 1]
    return (opener not in SENTENCE and nxt.position is not None and len(nxt.mentions) == 1
            and "one" in nxt.tokens)


def _told_by_relation(tokens: list[str], facts: list[Fact]) -> str | None:
    """ "the one below" with no anchor: the one part a fact placed by that relation
    ("the small circular pin below it"), if exactly one was."""
    if not tokens or tokens[-1] not in ("above", "below", "leftof", "rightof"):
        return None
    called = {f.component for f in facts if f.component and f.locator.relation == tokens[-1]
              and f.ids and len(f.ids) == 1}
    return called.pop() if len(called) == 1 else None
