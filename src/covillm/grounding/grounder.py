"""The deterministic grounder: operator messages + detections → assignments and assembly order.

Each message is cut into clauses (at ``. ; ! ? , /``, "and", "then", "finally"). A clause holds
part *mentions* (``[size] [shape] noun``) and a *locator* (sides, corners, extremes, ordinals
"second from the left", rows and columns, relations to another named part, size ranks, ids drawn on
the overlay). A mention with a locator is a classification fact; mentions in a clause with an
instruction verb or ordering word ("assemble", "first", "then", "before", a numbered list) are the
instruction. Short mentions ("the gear", "the square pin", "the big one") stand for the one fully
named part they fit. Facts from a later message replace those of an earlier one about the same part
or detection, so an answer to a question merges with the request; a message that is only a locator
("part 4") answers for the first instructed part still unplaced.

The grounder never guesses: an unknown part, a contradiction, an ambiguous mention or location, a
cue that points at nothing, an instructed part never located and a missing instruction each become
an :class:`~covillm.grounding.cues.Issue` whose message is the question for the operator. Words it
cannot parse become non-blocking issues: still a question, never a silently shorter plan.
"""


from __future__ import annotations

import copy
from collections.abc import Sequence

from covillm.catalog import Catalog
from covillm.grounding import sizes, spatial
from covillm.grounding import unsettled as asks
from covillm.grounding.among import split_picks
from covillm.grounding.clause_kinds import CORRECTING, bare_listing, go_ahead, lead_item
from covillm.grounding.corrected import only_moved, revised, swaps
from covillm.grounding.cues import Cues, Grounding, GroundingError, Issue, IssueCode
from covillm.grounding.disfluency import fluent
from covillm.grounding.ellipsis import (
    complete_kinds,
    distribute_pairs,
    it_in_order,
    names_a_group,
    postnominal,
    scoped_kind,
)
from covillm.grounding.ends import between_ends, by_constraints, positions_clash
from covillm.grounding.instructed import Instructing
from covillm.grounding.joins import continues, the_line_again
from covillm.grounding.language import Mention
from covillm.grounding.leftover import left_as_remaining
from covillm.grounding.locator import Locator
from covillm.grounding.naming import names_in, only_names
from covillm.grounding.order import (
    ANY_ORDER,
    BY_SIZE,
    IN_ORDER,
    ORDER_ALL,
    ORDER_NAMED,
    ORDER_REST,
    REVERSED,
    SIZE_STARTS,
    find_sort,
    instruction_text,
)
from covillm.grounding.parse import Clause, ClauseParser
from covillm.grounding.questions import dedupe, first_issues, ids_phrase, pending_code
from covillm.grounding.recap import grounded_with_recaps
from covillm.grounding.resolve import Fact, only_part, sharing
from covillm.grounding.segment import counting_scope, list_markers, split
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import Comparative, vocabulary_for
from covillm.perception.detections import DetectionsFile


class Grounder(Instructing):
    """Parses operator messages against one catalog (reuse it: the vocabulary is built once)."""

    def __init__(self, catalog: Catalog, tol_px: float = spatial.TOL_PX,
                 margin_px: float = spatial.MARGIN_PX) -> None:
        self.catalog = catalog
        self.vocab = vocabulary_for(catalog)
        self.tol = tol_px
        self.margin = margin_px
        self._names = set(catalog.names())
        self._faces = [sizes.face_area_m2(p) for p in catalog.parts]
        self._attrs = {
            p.name: (p.category.split()[-1],
                     p.category.split()[0] if " " in p.category else None, p.size)
            for p in catalog.parts
        }

    # ---------------------------------------------------------------- parsing
    def clauses(self, message: str) -> list[tuple[Clause, str]]:
        tokens = fluent(tokenize(message, self.vocab))
        for step in (split_picks, left_as_remaining, it_in_order, postnominal, distribute_pairs,
                     complete_kinds, counting_scope, list_markers):  # each a token pass, in turn
            tokens = step(tokens)
        return [(ClauseParser(c).parse(), opener) for c, opener in split(tokens)]

    # ---------------------------------------------------------------- main
    def ground(self, detections: DetectionsFile, messages: Sequence[str]) -> Grounding:
        """Ground ``messages`` (oldest first) on ``detections``.

        One grounder serves every call for its catalog (the console plans on worker threads), so
        the one value a call adds, the picture's centre, is set on a shallow copy for that call:
        the shared grounder is never written to."""
        call = copy.copy(self)
        size = detections.frame.intrinsics
        call.centre = (size.width / 2, size.height / 2)
        said = [messages] if isinstance(messages, str) else messages  # a recap is a check:
        return grounded_with_recaps(lambda ms: call._ground(detections, ms),  # (recap.py)
                                    lambda text: [c for c, _ in call.clauses(text)], call._fits,
                                    said)

    def _ground(self, detections: DetectionsFile, messages: Sequence[str]) -> Grounding:
        messages = [m for m in messages if m and m.strip()]
        if not messages:
            raise GroundingError("no operator message given")
        points = spatial.points_of(detections)
        by_id = {p.id: p for p in points}
        issues: list[Issue] = []
        parsed = [self.clauses(m) for m in messages]
        self.correcting = frozenset(k for k, cl in enumerate(parsed) if any(
            set(c.tokens) & CORRECTING for c, _ in cl))  # (self is this call's copy)
        the_line_again(parsed)
        for c in bare_listing(parsed):  # "#7 sm gear, #4 med rect pin": the order
            c.instr = True

        # every fully named part, for the short mentions
        full: list[str] = []
        for clauses in parsed:
            for c, _ in clauses:
                for m in [*c.mentions, *(r for r in c.locator.refs if isinstance(r, Mention))]:
                    name = self._canonical(m)
                    if name and name not in full:
                        full.append(name)

        def resolve(m: Mention) -> tuple[str | None, Issue | None]:
            if m.unknown:
                return None, Issue(
                    IssueCode.UNKNOWN_PART,
                    f"I do not know a part called '{m.unknown}'. The parts I know are: "
                    f"{', '.join(self.catalog.names())}. Which one did you mean?")
            if isinstance(m.size, Comparative):
                return self._compared(m, full)
            name = self._canonical(m)
            if name:
                return name, None
            if m.noun is None or m.noun in ("it", "it2", "them"):
                return None, None
            fits = [n for n in full if self._fits(m, n)]
            if len(fits) == 1:
                return fits[0], None
            if len(fits) > 1:
                return None, Issue(
                    IssueCode.AMBIGUOUS_REFERENCE,
                    f"'the {m.text}' could be the {' or the '.join(fits)}. Which one do you mean?")
            options = [p.name for p in self.catalog.parts if self._fits(m, p.name)]
            return None, Issue(
                IssueCode.INCOMPLETE_NAME,
                f"Which {m.text} do you mean: the {' or the '.join(options)}?")

        facts: list[Fact] = []
        bare: list[tuple[int, Locator]] = []
        instr_msgs: list[tuple[int, list[tuple[Clause, Mention | Locator]]]] = []
        unparsed: list[str] = []
        unparsed_names: set[str] = set()  # parts named in words the parser did not understand
        for k, clauses in enumerate(parsed):
            self._read_message(k, clauses, points, resolve, facts, bare, instr_msgs, issues,
                               unparsed, unparsed_names)

        for f in facts:  # names completed while reading ("the gear ... is the medium one")
            name = self._canonical(f.mention)
            if name and name not in full:
                full.append(name)
        lone = only_part(points, full, facts)
        if lone is not None:  # one part in view and one name said: that part is it
            facts.append(lone)
            only = frozenset({lone.component})
            unparsed[:] = [u for u in unparsed  # and words that only named it are understood
                           if set(names_in(u.split(), self.vocab, self.catalog)) != {only}]

        # components of facts ("the pin on the left" with two pins named: settled by its place)
        deferred: list[tuple[Fact, Issue]] = []
        for f in facts:
            if f.component is None:
                f.component, iss = resolve(f.mention)
                if iss and iss.code is IssueCode.AMBIGUOUS_REFERENCE:
                    deferred.append((f, iss))
                elif iss:
                    issues.append(iss)

        # locate: absolute cues first, relations once their references are placed
        self._locate_all(facts, points, by_id, resolve)

        # instruction (the last message that gives one)
        ordered = False
        all_parts = False
        named_in_order = False
        seq: list[tuple[Clause, Mention | Locator]] = []
        sort: tuple[str, str] | None = None
        quantified = False
        earlier: list[Mention] = []  # parts an earlier order named, that a later one replaced
        joined: list[tuple[Clause, str]] = []  # earlier messages this order goes on from
        issues.extend(only_moved(instr_msgs, parsed, facts, lambda m: resolve(m)[0]))
        if instr_msgs:
            k, items = instr_msgs[-1]
            j = len(instr_msgs) - 1
            while j > 0 and continues(parsed[instr_msgs[j][0]], instr_msgs[j][1]):
                j -= 1  # "A first. over. // then B. over. // then C. out.": one order
                joined = [*parsed[instr_msgs[j][0]], *joined]
                items = [*instr_msgs[j][1], *items]  # "... // and then the pin too"
            earlier = [m for _, its in instr_msgs[:j] for _, m in its if isinstance(m, Mention)]
            text = instruction_text(parsed[k])  # (not "between those two" said of a place)
            seq = self._order(items)
            if positions_clash(items):
                issues.append(Issue(IssueCode.AMBIGUOUS_ORDER, "Two parts were given the same "
                                    "step. In which order should I assemble the parts?"))
            ordered = len(seq) >= 2 and not ANY_ORDER.search(text)
            sort = find_sort(text)
            if BY_SIZE.search(text) and (sort is None or sort[0] not in SIZE_STARTS):
                issues.append(Issue(IssueCode.AMBIGUOUS_ORDER,
                                    "By size from the biggest or from the smallest?"))
            quantified = bool(ORDER_ALL.search(text) or ORDER_NAMED.search(text)
                              or ORDER_REST.search(text)) and not scoped_kind(text.split())
            if (not seq and sort and not ORDER_ALL.search(text)
                    and (names_a_group(text.split()) or ORDER_NAMED.search(text))):
                named_in_order = True  # "both rectangular pins ... big to small", "assemble them
                # from the bottom up": that group, the parts named
                ordered = not ANY_ORDER.search(text)
            elif not seq and (ORDER_ALL.search(text) or sort):
                all_parts = True
                ordered = bool(IN_ORDER.search(text) or sort) and not ANY_ORDER.search(text)
            elif not seq and (IN_ORDER.search(text) or ORDER_NAMED.search(text)
                              or REVERSED.search(text)):
                named_in_order = True  # "assemble them in that order": what was named, as named
                ordered = bool(IN_ORDER.search(text) or REVERSED.search(text)) and (
                    not ANY_ORDER.search(text))

        # bare answers ("part 4") bind to the first instructed part not yet placed
        names_in_items: list[str] = []
        for _, it in seq:
            if isinstance(it, Mention):
                item_name, _ = resolve(it)
                if item_name and item_name not in names_in_items:
                    names_in_items.append(item_name)
        self._bind_answers(bare, facts, points, by_id, names_in_items or full, unparsed, resolve)

        merge_issues: list[Issue] = []
        assign = self._merge(facts, merge_issues)
        issues.extend(merge_issues)
        superseded = self._superseded(facts)
        for idx, f in enumerate(facts):
            if f.pending and idx not in superseded:
                issues.append(Issue(pending_code(f.pending), f.pending))

        by_place: dict[int, str] = {}
        owner = {d: c for c, d in assign.items()}
        for f, iss in deferred:
            ids, _ = self._locate(Fact(Mention(), f.locator, 0, component="?"), points, by_id,
                                  assign, resolve)
            name = owner.get(ids[0]) if ids and len(ids) == 1 else None
            if name is not None and self._fits(f.mention, name):
                by_place[id(f.mention)] = name
            else:
                issues.append(iss)

        shared = sharing(facts)  # names said of several parts, once their places are read
        named_at = [*assign.items(), *((c, d) for c, ids in shared.items() for d in ids)]
        issues.extend(sizes.misfits(sorted(set(named_at), key=lambda x: x[1]),
                                    detections, self.catalog, self._faces))
        order_clauses = parsed[instr_msgs[-1][0]] if instr_msgs else []
        order_text = " ".join(" ".join(c.tokens) for c, _ in order_clauses)
        instructed, repeated = self._instructed(seq, order_clauses, points, by_id, assign, full,
                                                names_in_items, resolve, issues, facts,
                                                by_place)
        if not instructed and len(assign) == 1 and any(go_ahead(c) for c, _ in parsed[-1]):
            instructed = list(assign)  # "the part you see is X // go ahead, assemble it"
        stepped = any(c.position is not None for c, _ in seq)  # ("the other way round: the
        if REVERSED.search(order_text) and len(instructed) >= 2 and not stepped:  # gear first")
            instructed = instructed[::-1]  # "..., in reverse order"
            ordered = True
        if repeated:
            issues.append(Issue(
                IssueCode.REPEATED_IN_ORDER,
                f"You named the {' and the '.join(dict.fromkeys(repeated))} more than once in the "
                "order. In which order should I assemble the parts?", blocking=False))
        if all_parts or named_in_order:
            instructed = sorted(assign, key=lambda c: self._mention_rank(c, facts))
            if named_in_order and sort:
                instructed = self._sorted(instructed, assign, by_id, sort, issues)
            if named_in_order and REVERSED.search(order_text):
                instructed = instructed[::-1]  # "assemble in reverse order": as named, reversed
        elif quantified and seq:
            # "assemble both, gear first": the items only order some of the named parts
            named = sorted(assign, key=lambda c: self._mention_rank(c, facts))
            rest = [n for n in named if n not in instructed]
            if not rest:  # "A then B, then the rest": parts nobody named
                issues.extend(asks.rest_unnamed(parsed[k], assign, detections))
            rest_sort = find_sort(" ".join(" ".join(c.tokens) for c, _ in order_clauses
                                           if c.sort and ORDER_REST.search(" ".join(c.tokens))))
            if rest and rest_sort is not None:
                # "the centre one first, then the other two left to right"
                instructed = instructed + self._sorted(rest, assign, by_id, rest_sort, issues)
                ordered = True
            elif rest:
                lasts = [n for (c, it), n in zip(seq, instructed, strict=False)
                         if c.position == "last"]
                head = [n for n in instructed if n not in lasts]
                instructed = head + rest + lasts
                ordered = ordered and len(rest) <= 1
        elif len(seq) == 1 and seq[0][0].position == "first" and instructed:
            instructed, ordered = self._after_first(seq, instructed, assign, facts, by_id,
                                                    order_clauses, issues, ordered)
        elif len(seq) >= 2 and {c.position for c, _ in seq} == {"first", "last"}:
            instructed, ends = between_ends(seq, instructed, [  # "start with A; B goes last"
                n for n in sorted(assign, key=lambda c: self._mention_rank(c, facts))
                if n not in instructed])
            issues.extend(ends)
        at = next((i for i, (c, _) in enumerate(order_clauses) if seq and c is seq[0][0]), None)
        if not all_parts and at is not None:
            instructed = self._sorted_after(order_clauses[at:], instructed, assign, by_id, issues)
        if seq and not all_parts and not any(i.blocking for i in issues):
            # asked only when nothing else is: an unknown first part ("the bearing, then B")
            # already makes its own question
            # the message the first item was said in ("A, that's X, then B // and C after both")
            k, at = next(((j, i) for j, cl in enumerate(parsed) for i, (c, _) in enumerate(cl)
                          if c is seq[0][0]), (instr_msgs[-1][0], 0))
            opener = parsed[k][at][1] if parsed[k][at][0] is seq[0][0] else None
            before = parsed[k - 1] if k > 0 and at == 0 and continues(parsed[k], seq) else []
            lead = lead_item([*before, *parsed[k]], len(before) + at)  # "A left // then B"
            lead_name, _ = resolve(lead) if lead is not None else (None, None)
            if opener == "then" and lead_name in assign:
                if lead_name not in instructed:
                    instructed.insert(0, lead_name)  # "A top right then B": A first
            elif opener in ("then", "finally") or (  # "A, the leftmost; then B": what first?
                    seq[0][0].tokens[0] in ("after", "before") and lead_name in assign
                    and lead_name not in instructed):  # "A at top right, after B": A then B?
                said = {"then": "what comes next", "finally": "what comes last"}.get(
                    opener or "", f"'{seq[0][0].tokens[0]}'")
                issues.append(Issue(IssueCode.AMBIGUOUS_ORDER, f"You said {said}, but not "
                                    "what comes first. In which order should I assemble them?"))
        # "... // actually skip #2": what is left out, said with the instruction or after it
        since = [x for msg in parsed[instr_msgs[-1][0]:] for x in msg] if instr_msgs else []
        left_out = self._left_out(since, points, by_id, assign, resolve)
        instructed = [n for n in instructed if assign.get(n) not in left_out]
        instructed = revised(parsed, self.correcting, instr_msgs[-1][0] if instr_msgs else None,
                             facts, instructed, lambda m: resolve(m)[0], issues)
        if all_parts:
            if sort:
                instructed = self._sorted(instructed, assign, by_id, sort, issues)
                if REVERSED.search(order_text):
                    instructed = instructed[::-1]  # "A, B, C from the left ... but backwards"
            unnamed = [d.id for d in detections.detections
                       if d.id not in assign.values() and d.id not in left_out]
            if unnamed:
                issues.append(Issue(
                    IssueCode.UNNAMED_PART,
                    f"You asked for every part, but I do not know what {ids_phrase(unnamed)} "
                    f"{'are' if len(unnamed) > 1 else 'is'}. Please name "
                    f"{'them' if len(unnamed) > 1 else 'it'}."))

        instructed, solved, kept = by_constraints([*joined, *order_clauses], seq, instructed,
                                                  assign, lambda m: resolve(m)[0])  # "B after A"
        issues.extend(solved)
        if repeated and set(repeated) <= kept:
            issues = [i for i in issues if i.code is not IssueCode.REPEATED_IN_ORDER]
        issues.extend(asks.order_checks([*joined, *order_clauses], since, instructed,
                                   lambda m: resolve(m)[0],
                                  self._fits))
        if instr_msgs and instr_msgs[-1][0] not in self.correcting:  # "A then B // X after A"
            issues.extend(asks.dropped([resolve(m)[0] for m in earlier], instructed, assign,
                                       left_out))
        unparsed = [u for u in unparsed if not only_names(u.split(), assign, self.vocab,
                                                          self.catalog) and not swaps(u)]
        issues.extend(asks.one_slot(shared, instructed, assign, order_clauses))
        issues.extend(asks.unsettled(
            asks.Unsettled(instructed, assign, facts, superseded, unparsed, unparsed_names,
                      bool(seq), all_parts, named_in_order, len(detections.detections)),
            order_clauses, self._fits, issues))
        issues = dedupe(issues)
        cues = Cues(assignments=dict(assign), instructed=tuple(instructed), ordered=ordered,
                    all_parts=all_parts, issues=tuple(issues), left_out=tuple(sorted(left_out)))
        if issues:
            first = first_issues(issues)
            question = " ".join(i.message for i in first)
            return Grounding(cues=cues, question=question, code=first[0].code)
        return Grounding(cues=cues, steps=tuple((n, assign[n]) for n in instructed))


_GROUNDERS: dict[int, tuple[Catalog, Grounder]] = {}


def ground(detections: DetectionsFile, messages: Sequence[str], catalog: Catalog) -> Grounding:
    """Ground the operator's ``messages`` (oldest first) on ``detections``."""
    held = _GROUNDERS.get(id(catalog))
    if held is None or held[0] is not catalog:
        held = (catalog, Grounder(catalog))
        _GROUNDERS[id(catalog)] = held
    return held[1].ground(detections, messages)
