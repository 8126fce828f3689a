"""The instructed order: text order, first/last/ordinals, numbered lists, before/after,
spatial or size sorts ("from left to right", "biggest to smallest") and bare listings.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable

from covillm.catalog import Catalog
from covillm.grounding import clock, spatial
from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.groups import counted_group
from covillm.grounding.language import Mention, RowMember
from covillm.grounding.locator import Locator
from covillm.grounding.parse import Clause
from covillm.grounding.questions import join_ids
from covillm.grounding.resolve import Fact, line_of
from covillm.grounding.segment import SENTENCE
from covillm.grounding.vocabulary import VERBS

ORDER_ALL = re.compile(r"\b(all|everything|every|each)\b")
ORDER_NAMED = re.compile(r"\b(them|those|these|both)\b")
IN_ORDER = re.compile(
    r"\b(in (that|this|the same|the given|the|the above|the listed|the following) order"
    r"|in order|in the order (i|you|they|it|as|given|listed|named|mentioned|described|said)"
    r"|same order|order (given|listed|named|described|mentioned|above))\b"
)
ORDER_REST = re.compile(r"\b(rest|others|everything else|all else"
                        r"|(?:the )?other (?:two|three|four|five|ones))\b")
"""The parts not yet ordered: "the gear first, then the rest"."""
REVERSED = re.compile(r"\b(?:in (?:the )?)?(?:reverse|reversed|opposite|backwards?) order\b"
                      r"|\b(?:the )?(?:reverse|opposite) of (?:the|that|this|my) (?:order|listing"
                      r"|list|sequence)\b"
                      r"|\bbut backwards?\b")  # (not "from the front backwards": a direction)
"""The order said, reversed: "A and B, in reverse order" is B then A; "in the reverse of that
listing", "in reverse of the order I listed them"; "the other way round" is rewritten to "in
reverse order" by the tokenizer (:data:`~covillm.grounding.vocabulary.OTHER_WAY`)."""
ANY_ORDER = re.compile(r"\b(any|whatever|whichever|no particular) order\b")
_SORT = re.compile(
    r"\b(?:from )?(the )?(left|right|top|bottom|biggest|smallest|big|small)( one| part)?"
    r"( to| towards| through| ->) (the )?(left|right|top|bottom|biggest|smallest|big|small)\b"
)
_SORT_UPDOWN = re.compile(
    r"\b(?:from )?(?:the )?(bottom(?= up| backward)|top(?= down| forward)) "
    r"(?:up|upwards|down|downwards|backwards?|forwards?)\b")


_DIAGONAL = re.compile(
    r"\b(?:from )?(?:the )?(top|bottom) (left|right)(?: corner)? (?:to|towards|through|->) "
    r"(?:the )?(?:top|bottom) (?:left|right)\b"
    r"|\bfrom (?:the )?(top|bottom) (left|right)(?: corner)? "
    r"(?:up|upwards|down|downwards|across)\b")
"""A sort along a diagonal: "from top left to bottom right", "from the bottom right up"."""

_FROM_SIDE = re.compile(r"(?:^|[.;!?] )(?:starting )?from the (left|right|top|bottom) :")
"""A listing's heading that names only its start: "From the left: A, B, C"."""

_WALKS = frozenset({"go", "going"})
"""Verbs of the eye walking over the layout, not of assembly."""

SIZE_STARTS = ("biggest", "smallest", "big", "small")
_SIZE_FIRST = re.compile(r"\b(biggest|smallest)(?: one| part)? first\b")
BY_SIZE = re.compile(r"\b(?:(?:in )?order of size|by size|sorted by size|according to size)\b")
"""An order by size whose direction still has to be said ("biggest first")."""
_CIRCULAR = re.compile(r"\b(clockwise|counterclockwise|anticlockwise|counter clockwise"
                       r"|anti clockwise)\b")
_CIRCLE_START = re.compile(r"\b(?:from|at|with|starting|beginning) (?:the )?(top|bottom|left|right)"
                           r"(?: (left|right))?")

def sort_key(start: str) -> Callable[[spatial.Point], float]:
    """The key that sorts parts from ``start`` onwards: a side ("left": ``u`` ascending) or a
    corner ("bottom-right": ``-(u + v)``, the projection on the diagonal travelled away from it).
    """
    if "-" in start:
        v, h = start.split("-")
        du = 1.0 if h == "left" else -1.0
        dv = 1.0 if v == "top" else -1.0
        return lambda p: du * p.u + dv * p.v
    return {"left": lambda p: p.u, "right": lambda p: -p.u, "top": lambda p: p.v,
            "bottom": lambda p: -p.v}[start]


LINEAR_STARTS = ("left", "right", "top", "bottom", "top-left", "top-right", "bottom-left",
                 "bottom-right")
"""The starts of a sort along a straight line: the four sides and the four corners."""


def find_sort(text: str) -> tuple[str, str] | None:
    """The side (or corner) an ordering starts from and its words: "from left to right" →
    ("left", ...), "from the bottom right up" → ("bottom-right", ...).

    The last such phrase counts: "From left to right: A, B, C. Assemble them from right to
    left" orders from the right."""
    text = clock.as_sides(text)  # "clockwise from twelve o'clock": from the top
    circ = _CIRCULAR.search(text)
    if circ is not None:
        # the start said right after the turn ("clockwise, starting from the top"), else right
        # before it in the same sentence ("from the top left, clockwise")
        start = _CIRCLE_START.search(text[:circ.end() + 40], circ.end())
        if start is None:
            opens = max(text.rfind(p, 0, circ.start()) for p in (". ", "; ", "! ", "? "))
            begin = max(opens + 1, circ.start() - 40, 0)
            start = _CIRCLE_START.search(text[:circ.start()], begin)
        where = ("-".join(g for g in start.groups() if g) if start else "")
        turn = "clockwise" if circ.group(1) == "clockwise" else "counterclockwise"
        return f"{turn}:{where}", circ.group(0) + (f" {start.group(0)}" if start else "")
    diagonal = [(m.start(), "-".join(g for g in m.groups() if g), m.group(0))
                for m in _DIAGONAL.finditer(text)]
    spans = [(m.start(), m.end()) for m in _DIAGONAL.finditer(text)]
    found = [(m.start(), m.group(2), m.group(0)) for m in _SORT.finditer(text)
             if not any(a <= m.start() < b for a, b in spans)]
    found += diagonal
    found += [(m.start(), m.group(1), m.group(0)) for m in _SORT_UPDOWN.finditer(text)]
    found += [(m.start(), m.group(1), m.group(0)) for m in _SIZE_FIRST.finditer(text)]
    found += [(m.start(), m.group(1), m.group(0)) for m in _FROM_SIDE.finditer(text)]
    if not found:
        return None
    _, side, words = max(found)
    return side, words


def _reading_order(sent: list[Clause]) -> tuple[str, str] | None:
    """ "Top row: A, B, C." with no direction said: a row is listed as it is read, from the
    left; a column from the top."""
    lines = [c for c in sent if c.locator.line is not None]
    if len(lines) != 1 or lines[0].instr or len(lines[0].locator.selectors) != 1 or (
            ":" not in lines[0].tokens):
        return None  # not "Top row first: A. then the bottom row: B" (an order of rows)
    head = lines[0].locator.line
    if head is None or head[0] not in ("row", "column"):
        return None
    return ("left", "from left to right") if head[0] == "row" else ("top", "from top to bottom")


SEQUENCE_WORDS = frozenset({"then", "first", "after", "before", "next", "finally", "last",
                             "second", "third", "fourth", "lastly"})
"""Words that give an order of their own, beside a sort phrase."""


def instruction_text(clauses: list[tuple[Clause, str]]) -> str:
    """The sentences of a message that hold an instruction, whose order and quantifier words
    ("both", "the other two") count: "the pin is the part between those two" only describes.
    When those sentences name no part, the whole message."""
    sentences: list[list[Clause]] = []
    for c, opener in clauses:
        if opener in SENTENCE or not sentences:
            sentences.append([])
        sentences[-1].append(c)
    said = [s for s in sentences if any(c.instr for c in s)]
    if not any(c.mentions for s in said for c in s):
        said = sentences  # "The rectangular pins are both in the front row: …. Big to small."
    return " ".join(" ".join(c.tokens) for s in said for c in s)


def _asked_before_names(sent: list[Clause]) -> bool:
    """Whether a listing's sentence asks for it before its first name, and only there ("back row,
    left to right please: A, B, C", "Assemble the top row from left to right: A, B, C"): then the
    names listed are the steps."""
    first = next((i for i, c in enumerate(sent) if c.mentions), None)
    if first is None:
        return False

    def asks(words: list[str]) -> bool:
        return bool(set(words) & (VERBS - _WALKS | {"first", "then"}))

    head = sent[first].tokens
    colon = head.index(":") if ":" in head else 0
    return ((any(asks(c.tokens) for c in sent[:first]) or asks(head[:colon]))
            and not asks(head[colon:]) and not any(asks(c.tokens) for c in sent[first + 1:]))


class Ordering:
    """The order-related steps of :class:`~covillm.grounding.grounder.Grounder`."""

    tol: float
    catalog: Catalog

    def _listing(self, clauses: list[tuple[Clause, str]], points: list[spatial.Point], k: int
                 ) -> tuple[list[Fact], list[Issue], set[int]]:
        """ "From left to right: A, B, C" (no verb): the parts in that spatial order."""
        facts: list[Fact] = []
        issues: list[Issue] = []
        used: set[int] = set()
        sentences: list[list[Clause]] = []
        for c, opener in clauses:
            if (opener in SENTENCE or not sentences
                    or (opener == "then" and c.locator.line is not None and not c.mentions)):
                sentences.append([])  # "top row first, left to right: A and B, then the bottom
            sentences[-1].append(c)  # row, right to left: C and D": one listing per row
        heading: Locator | None = None  # "left column." said as a sentence of its own
        prev: list[Clause] = []
        for sent in sentences:
            prev, before = sent, prev
            if (len(sent) == 1 and not sent[0].mentions and sent[0].locator.line is not None
                    and len(sent[0].locator.selectors) == 1 and not sent[0].instr):
                heading = sent[0].locator
                continue
            text = " ".join(" ".join(c.tokens) for c in sent)
            m = find_sort(text) or _reading_order(sent)
            circular = m is not None and ":" in m[0] and bool(m[0].split(":")[1])
            asked = _asked_before_names(sent)  # "back row, left to right please: A, B, C"
            if m is None or (m[0] not in LINEAR_STARTS and not circular) or (not asked and any(
                c.instr and any(t in VERBS - _WALKS for t in c.tokens) for c in sent
            )):  # "go clockwise from the bottom right: A, B, C" is still a listing
                continue
            names = [mm for c in sent for mm in c.mentions]
            numbers = [x for c in sent for x in
                       ([c.locator.id] if c.locator.id is not None else []) + c.numbers]
            side = m[0]
            if not names and len(numbers) == len(points):
                # "from left to right: 2, 4, 1, 3" restates the ids: check it
                used.update(id(c) for c in sent)
                truth = [p.id for p in self._along(points, side)[0]]
                if numbers != truth:
                    issues.append(Issue(
                        IssueCode.CONTRADICTION,
                        f"You listed the parts {m[1]} as {join_ids(numbers)}, but I see them "
                        f"as {join_ids(truth)}. Which is right?"))
                continue
            if len(names) < 2 or any(mm.size is None for mm in names):
                continue  # "all three, the pins first from left to right": a sort, no listing
            used.update(id(c) for c in sent)
            pts = points
            line = next((c.locator for c in sent if c.locator.line is not None
                         and len(c.locator.selectors) == 1), heading)
            if line is not None:
                # "Front row, left to right: A, B": the listing runs along that row
                axis, sel = line.line  # type: ignore[misc]
                group = line_of(points, RowMember("row" if axis == "row" else "column", sel))
                pts = group or []
            else:  # "there is a row of three pins along the front. From left to right, ..."
                pts = next((g for c in [*sent, *before]
                            if (g := counted_group(c, points, len(names), self.tol))), points)
            if len(names) != len(pts):
                issues.append(Issue(
                    IssueCode.LISTING_COUNT,
                    f"You listed {len(names)} parts '{m[1]}', but I see {len(pts)}. "
                    "Which part is which?"))
                continue
            order, level = self._along(pts, side)
            if level:
                issues.append(Issue(
                    IssueCode.AMBIGUOUS_LOCATION,
                    f"Some parts are level, so '{m[1]}' does not tell them apart. "
                    "Which part is which?"))
                continue
            for rank, (mm, p) in enumerate(zip(names, order, strict=True), start=1):
                words = [f"{spatial.ordinal(rank)} {m[1]}"]
                facts.append(Fact(mm, Locator(words=words, id=p.id), k))
            if asked:  # the listing is the instruction: its names are the steps, in turn
                for c in sent:
                    if c.mentions:
                        c.instr, c.linker = True, False
                        used.discard(id(c))
        return facts, issues, used

    def _along(self, pts: list[spatial.Point], start: str
               ) -> tuple[list[spatial.Point], bool]:
        """``pts`` in the order a listing's sort says (a side, a corner or a turn: "clockwise
        from the bottom right"), and whether two are level so the order is not fixed."""
        if ":" in start:
            turn, where = start.split(":")
            return clock.around(list(pts), turn, where)
        key = sort_key(start)
        order = sorted(pts, key=key)
        return order, any(abs(key(b) - key(a)) <= self.tol for a, b in itertools.pairwise(order))

    def _sorted_after(self, clauses: list[tuple[Clause, str]], instructed: list[str],
                      assign: dict[str, int], by_id: dict[int, spatial.Point],
                      issues: list[Issue]) -> list[str]:
        """ "Take all four: A, B, C, D. Go by size, largest first": a sort said from the
        instruction on (not a listing's), with no order words of its own, orders the parts the
        words list."""
        after = " ".join(" ".join(c.tokens) for c, _ in clauses)
        sort_after = find_sort(after)
        if (not sort_after or len(instructed) < 2 or not all(n in assign for n in instructed)
                or SEQUENCE_WORDS & set(after.replace(sort_after[1], " ").split())
                or REVERSED.search(after)):  # "... in that order but backwards": reversed
            return instructed
        scratch: list[Issue] = []
        by_sort = self._sorted(list(instructed), assign, by_id, sort_after, scratch)
        if by_sort != instructed:
            issues.extend(scratch)
        return by_sort

    def _footprint(self, name: str) -> float:
        """The catalog footprint ``w·h`` (m²) that orders parts by size."""
        w, h = self.catalog.get(name).footprint
        return w * h

    def _mention_rank(self, name: str, facts: list[Fact]) -> tuple[int, int]:
        for i, f in enumerate(facts):
            if f.component == name:
                return (f.msg, i)
        return (999, 0)

    def _sorted(self, names: list[str], assign: dict[str, int], by_id: dict[int, spatial.Point],
                m: tuple[str, str], issues: list[Issue]) -> list[str]:
        start = m[0]
        key: dict[str, float]
        if start in LINEAR_STARTS:
            along = sort_key(start)
            key = {n: along(by_id[assign[n]]) for n in names}
            vals = sorted(key.values())
            if any(b - a <= self.tol for a, b in itertools.pairwise(vals)):
                issues.append(Issue(
                    IssueCode.AMBIGUOUS_ORDER,
                    f"Two parts are level, so '{m[1]}' does not fix the order. "
                    "In which order should I assemble them?"))
        elif ":" in start:
            return self._around(names, assign, by_id, start, m[1], issues)
        else:
            sign = -1.0 if start in ("biggest", "big") else 1.0
            key = {}
            for n in names:
                key[n] = sign * self._footprint(n)
        return sorted(names, key=lambda n: key[n])

    def _around(self, names: list[str], assign: dict[str, int],
                by_id: dict[int, spatial.Point], start: str, words: str, issues: list[Issue]
                ) -> list[str]:
        """ "Clockwise from the top left" over named parts (:func:`around`)."""
        turn, where = start.split(":")
        pts = [by_id[assign[n]] for n in names]
        if not where or len(pts) < 2:
            issues.append(Issue(IssueCode.AMBIGUOUS_ORDER,
                                f"Where should '{words}' start? Tell me the first part."))
            return names
        ordered, level = clock.around(pts, turn, where)
        if level:
            issues.append(Issue(IssueCode.AMBIGUOUS_ORDER,
                                f"Two parts lie in the same direction, so '{words}' does not fix "
                                "the order. In which order should I assemble them?"))
        owner = {assign[n]: n for n in names}
        return [owner[p.id] for p in ordered]

    def _after_first(self, seq: list[tuple[Clause, Mention | Locator]], instructed: list[str],
                     assign: dict[str, int], facts: list[Fact],
                     by_id: dict[int, spatial.Point], order_clauses: list[tuple[Clause, str]],
                     issues: list[Issue], ordered: bool) -> tuple[list[str], bool]:
        """ "pin first please": the one other named part follows; the rest by a sort said after
        it ("do the remaining one first, then top to bottom"); with several and no sort, their
        order is asked. Returns the order and whether the words fix it."""
        named = sorted(assign, key=lambda c: self._mention_rank(c, facts))
        rest = [n for n in named if n not in instructed]
        then_sort = find_sort(" ".join(" ".join(c.tokens) for c, _ in order_clauses
                                       if c is not seq[0][0] and c.sort))
        if len(rest) == 1:
            return [*instructed, *rest], True
        if rest and then_sort is not None:
            return [*instructed, *self._sorted(rest, assign, by_id, then_sort, issues)], True
        if rest:
            issues.append(Issue(IssueCode.AMBIGUOUS_ORDER,
                                f"The {instructed[0]} goes first; in which order should the "
                                f"{' and the '.join(rest)} follow?"))
        return instructed, ordered

    def _order(self, items: list[tuple[Clause, Mention | Locator]]
               ) -> list[tuple[Clause, Mention | Locator]]:
        """Text order, then "first"/"last"/ordinals/numbered lists, then before/after pairs."""
        seq = list(items)
        for i in range(len(seq) - 1):
            c = seq[i][0]
            if c.after_swap and seq[i + 1][0] is c:
                seq[i], seq[i + 1] = seq[i + 1], seq[i]
            if c.before_next and seq[i + 1][0] is not c:
                seq[i], seq[i + 1] = seq[i + 1], seq[i]
        listed = [x for x in seq if x[0].list_marker is not None]
        if listed and len(listed) == len(seq):
            seq = sorted(seq, key=lambda x: x[0].list_marker or 0)
        explicit = {i: x[0].position for i, x in enumerate(seq) if isinstance(x[0].position, int)}
        firsts = [x for x in seq if x[0].position == "first"]
        lasts = [x for x in seq if x[0].position == "last"]
        middle = [x for x in seq if x[0].position is None]
        out = firsts + middle + lasts
        if explicit:
            slots: list[tuple[Clause, Mention | Locator] | None] = [None] * len(seq)
            rest = list(out)
            for i, pos in explicit.items():
                j = int(pos) - 1
                if 0 <= j < len(slots) and slots[j] is None:
                    slots[j] = seq[i]
                else:
                    rest.append(seq[i])
            it = iter(rest)
            out = [s if s is not None else next(it) for s in slots]
        return out
