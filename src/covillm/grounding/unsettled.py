"""What the words leave unsettled once the parts are placed and the order is read: the questions
the grounder still has to ask.

Each rule asks about one gap, never guesses it:

- an instructed part with no place (unless a contradiction about it is asked already; a fact a
  later message superseded is no contradiction: "wait no, the middle one is the pin" takes the
  gear's place back, and the gear is then unplaced);
- no instruction at all, or one that names no part;
- words the parser did not understand (asked, not dropped);
- more parts asked for than are in view;
- a kind asked for in the plural ("assemble the gears") when only one of that kind was named;
- and, as the last guard, any instructed part without a detection: a plan step is never made
  for a part that has no place.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

from covillm.grounding.clause_kinds import NEGATIONS, REASONS
from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.ellipsis import placed_it, plural_kinds
from covillm.grounding.language import Mention
from covillm.grounding.mentions import SIZES, plural_name_at
from covillm.grounding.order import ORDER_REST, SEQUENCE_WORDS
from covillm.grounding.parse import Clause
from covillm.grounding.questions import ids_phrase, join_ids
from covillm.grounding.resolve import Fact
from covillm.grounding.vocabulary import GROUP_COUNTS, PluralNoun
from covillm.perception.detections import DetectionsFile


@dataclass(frozen=True)
class Unsettled:
    """The state the questions are read from."""

    instructed: list[str]
    assign: dict[str, int]
    facts: list[Fact]
    superseded: set[int]
    unparsed: list[str]
    unparsed_names: set[str]
    has_items: bool
    all_parts: bool
    named_in_order: bool
    n_detections: int


def unsettled(s: Unsettled, order_clauses: list[tuple[Clause, str]],
              fits: Callable[[Mention, str], bool], asked: list[Issue]) -> list[Issue]:
    """The questions ``s`` leaves (module docstring); ``asked``: the issues found before."""
    out: list[Issue] = []
    assign, instructed = s.assign, s.instructed
    instr_clauses = [c for c, _ in order_clauses if c.instr]
    last = max((f.msg for f in s.facts), default=0)
    named_here = {f.component for f in s.facts if f.msg == last and f.component in assign}
    if (len(instructed) == 1 and len(named_here) >= 2 and instr_clauses
            and all(not c.mentions and c.locator.empty and c.position is None
                    for c in instr_clauses)
            and any({"it", "that", "this"} & set(c.tokens) for c in instr_clauses)):
        # "big gear on the left, small gear top right, pin in the middle. do it like the sheet
        # says": "it" after several parts names none of them
        out.append(Issue(IssueCode.AMBIGUOUS_REFERENCE,
                         f"You named {len(named_here)} parts. Which of them should I assemble, "
                         "and in which order?"))
    contradicted = {f.component for idx, f in enumerate(s.facts)
                    if f.component and f.ids and len(f.ids) == 1 and f.component not in assign
                    and idx not in s.superseded}
    for want in instructed:
        if want not in assign and want not in contradicted and not any(
                f.component == want and f.pending for f in s.facts):
            out.append(Issue(
                IssueCode.UNNAMED_INSTRUCTED,
                f"You asked me to assemble the {want}, but did not say where it is. "
                f"Which part is the {want}?", blocking=want not in s.unparsed_names))
    named_text = ", ".join(f"the {n}" for n in assign) or "no part"
    if not s.has_items and not instructed and not s.all_parts and not s.named_in_order:
        out.append(Issue(
            IssueCode.NO_INSTRUCTION,
            f"What should I assemble, and in which order? So far you named {named_text}."))
    for u in s.unparsed:
        out.append(Issue(
            IssueCode.UNPARSED, f"I did not understand '{u}'. Could you say it another way "
            "(for example 'the leftmost part is the small gear')?", blocking=False))
    if len(instructed) > s.n_detections:
        out.append(Issue(
            IssueCode.TOO_MANY,
            f"You asked for {len(instructed)} parts but I see only {s.n_detections}. "
            "Which ones should I assemble?"))
    for said in [m for c, _ in order_clauses if c.instr for m in plural_kinds(c.tokens)]:
        kind = f"{said.text}s"
        if len(one := [n for n in instructed if fits(said, n)]) == 1:
            # "the gear in the middle is small. assemble the gears.": one is no plural
            out.append(Issue(
                IssueCode.UNNAMED_INSTRUCTED,
                f"You asked for the {kind}, but the only one you named is the {one[0]}. "
                f"Which parts are the other {kind}?"))
    if not instructed and not any(i.blocking for i in [*asked, *out]):
        # "Assemble both parts." with none named: never an empty plan
        out.append(Issue(
            IssueCode.NO_INSTRUCTION,
            f"Which parts should I assemble, and in which order? So far you named "
            f"{named_text}."))
    if not asked and not out:
        out.extend(Issue(IssueCode.UNNAMED_INSTRUCTED, f"Which part is the {n}?")
                   for n in instructed if n not in assign)  # never a step with no place
    return out


def broken_precedence(order_clauses: list[tuple[Clause, str]], instructed: list[str],
                      name_of: Callable[[Mention], str | None],
                      fits: Callable[[Mention, str], bool]) -> list[Issue]:
    """ "Actually the small gear has to go in first, and the medium gear still has to come
    before it": a part said to come before (after) the part named just before it, where the
    order read puts it the other way, is a contradiction to ask about, not a plan."""
    out: list[Issue] = []
    for c, _ in order_clauses:
        kinds = [m for m in c.mentions if isinstance(m.noun, PluralNoun) or (
            m.size is None and m.noun in ("gear", "pin"))]
        if c.position in ("first", "last") and len(kinds) == 1 and len(c.mentions) == 1:
            # "pins first": every instructed part of that kind before (after) the others
            kind = kinds[0]
            mine = [i for i, n in enumerate(instructed) if fits(kind, n)]
            rest = [i for i in range(len(instructed)) if i not in mine]
            if mine and rest and ((c.position == "first" and max(mine) > min(rest))
                                  or (c.position == "last" and min(mine) < max(rest))):
                out.append(Issue(IssueCode.AMBIGUOUS_ORDER,
                                 f"You said the {kind.noun}s {c.position}, but the order I read "
                                 "mixes them with the others. In which order should I assemble "
                                 "them?"))
    for j, (c, _) in enumerate(order_clauses):
        if c.relative_to is None and len(c.mentions) == 2 and "before" in c.tokens:
            # "big rectangular before small circular": the first named comes first
            x, y = name_of(c.mentions[0]), name_of(c.mentions[1])
            if x and y and x != y and x in instructed and y in instructed and (
                    instructed.index(x) > instructed.index(y)):
                out.append(Issue(IssueCode.AMBIGUOUS_ORDER,
                                 f"You said the {x} comes before the {y}, but the order I read "
                                 "puts it after. In which order should I assemble them?"))
            continue
        if c.relative_to is None or not c.mentions:
            continue
        earlier = [m for x, _ in order_clauses[:j] for m in x.mentions]
        x, y = name_of(c.mentions[0]), name_of(earlier[-1]) if earlier else None
        if x is None or y is None or x == y or x not in instructed or y not in instructed:
            continue
        if (instructed.index(x) < instructed.index(y)) != (c.relative_to == "before"):
            out.append(Issue(
                IssueCode.AMBIGUOUS_ORDER,
                f"You said the {x} comes {c.relative_to} the {y}, but also an order that puts it "
                f"{'after' if c.relative_to == 'before' else 'before'}. In which order should I "
                "assemble them?"))
    return out


def miscounted(order_clauses: list[tuple[Clause, str]], instructed: list[str],
               fits: Callable[[Mention, str], bool]) -> list[Issue]:
    """ "Assemble both" (or "all three") when the words give a different number of parts: the
    count is the operator's own check, so a plan of another size is asked about."""
    for c, _ in order_clauses:
        if not c.instr:
            continue
        toks = c.tokens
        if "them" in toks and len(instructed) == 1:
            # "do them biggest first": several parts, but the words gave one to assemble
            return [Issue(IssueCode.AMBIGUOUS_REFERENCE,
                          f"You said them, but I have only the {instructed[0]} to assemble from "
                          "your words. Which parts do you mean?")]
        for i, t in enumerate(toks):
            said = t == "both" or (t in GROUP_COUNTS and i > 0 and toks[i - 1] in ("all", "the"))
            kind = toks[i + 1] if i + 1 < len(toks) and toks[i + 1] in ("gear", "pin") else None
            if said and kind is not None and t != "both":
                # "assemble the three gears" with two gears named
                have = sum(fits(Mention(noun=kind), n) for n in instructed)
                if GROUP_COUNTS[t] != have:
                    return [Issue(IssueCode.AMBIGUOUS_REFERENCE,
                                  f"You said {t} {kind}s, but I have {have} from your words. "
                                  "Which parts do you mean?")]
                continue
            if not said:
                continue
            if GROUP_COUNTS[t] != len(instructed):
                return [Issue(IssueCode.AMBIGUOUS_REFERENCE,
                              f"You said {t}, but I have {len(instructed)} part"
                              f"{'' if len(instructed) == 1 else 's'} to assemble from your words. "
                              "Which parts do you mean?")]
    return []


def first_of_one(order_clauses: list[tuple[Clause, str]], instructed: list[str]) -> list[Issue]:
    """ "Do the front one first." with one part to assemble: "first" promises a next step the
    words do not give, so ask for it rather than plan one part."""
    if len(instructed) == 1 and any(c.instr and c.position == "first" for c, _ in order_clauses):
        return [Issue(IssueCode.AMBIGUOUS_ORDER,
                      f"You said to do the {instructed[0]} first. What comes after it?")]
    return []


_NEGATED_STEP = frozenset({"first", "last", "start", "begin", "before", "after", "go", "goes"})


def unchecked_rule(order_clauses: list[tuple[Clause, str]]) -> list[Issue]:
    """ "Never start with a gear", "the gear must not go first": a rule about the order that the
    grounder does not read would be ignored by a plan; ask instead."""
    for c, _ in order_clauses:
        toks = c.tokens
        if "never" in toks or any(
                t in ("not", "don't", "dont", "mustn't", "shouldn't") and set(toks[i + 1:i + 4])
                & _NEGATED_STEP for i, t in enumerate(toks)):
            return [Issue(IssueCode.AMBIGUOUS_ORDER,
                          f"I cannot check the rule '{' '.join(toks)}'. Please tell me the order "
                          "step by step.")]
    return []


_MATTERS = frozenset({"matters", "matter", "important", "careful", "counts", "critical"})
"""Words that, said of the order, ask for one: "the order matters, so be careful"."""

_ORDER_CUES = SEQUENCE_WORDS | {"fifth", "followed", "same", "named", "listed", "reverse",
                                "reversed"}
"""Words that give an order ("in the same order", "reversed"), beyond the step words ("that" and
"this" only before "order": "in that order", not "for this assembly")."""


_THAT_ORDER = re.compile(r"\b(?:that|this) order\b")


def order_unsaid(since: list[tuple[Clause, str]], instructed: list[str]) -> list[Issue]:
    """ "Assemble A and B. The order matters.": the words say an order is wanted and give none
    (no step word, no sort, no numbered list): the order named is no answer; ask."""
    if len(instructed) < 2 or not any(
            set(c.tokens) & {"order", "sequence"} and set(c.tokens) & _MATTERS
            for c, _ in since):
        return []
    if any(opener == "then" or c.position is not None or c.sort is not None or c.ranks
           or c.list_marker is not None or set(c.tokens) & _ORDER_CUES
           or _THAT_ORDER.search(" ".join(c.tokens)) for c, opener in since):
        return []
    return [Issue(IssueCode.AMBIGUOUS_ORDER, f"You said the order matters, but not which it is. "
                  f"In which order should I assemble the {' and the '.join(instructed)}?")]


_OF_A_PLACE = frozenset({"from", "of", "than", "around", "near", "by", "with", "to", "beside"})
"""Words before "everything else" that make it part of a place ("far from everything else")."""


def _both_named(tokens: list[str]) -> list[str]:
    """The full names said after "both" in the plural ("both big rectangular pins")."""
    return [" ".join(map(str, name)) for i, t in enumerate(tokens[:-2]) if t == "both"
            and (name := plural_name_at(tokens, i + 1)) is not None and name[0] in SIZES]


def one_slot(shared: dict[str, set[int]], instructed: list[str], assign: dict[str, int],
             order_clauses: list[tuple[Clause, str]]) -> list[Issue]:
    """A name the words give several parts ("the two on the left are small gears"), asked for
    with no place that picks one, or asked for in the plural ("assemble both small gears"): the
    board holds one part of each name, so ask which."""
    out: list[Issue] = []
    for name in {n for c, _ in order_clauses for n in _both_named(c.tokens)} - set(shared):
        if name in instructed:  # "Both big rectangular pins: the one at the top left first, ..."
            out.append(Issue(IssueCode.AMBIGUOUS_REFERENCE, f"You asked for both {name}s, and "
                             f"the board holds one {name}. Which one should I assemble?"))
    for name, ids in shared.items():
        plural = any(c.instr and any(isinstance(t, PluralNoun) and t == name.split()[-1]
                                     for t in c.tokens) and name.split()[0] in c.tokens
                     for c, _ in order_clauses)
        if name in instructed and (name not in assign or plural):
            out.append(Issue(IssueCode.AMBIGUOUS_REFERENCE,
                             f"Parts {join_ids(sorted(ids))} are all {name}s, and the board "
                             f"holds one {name}. Which one should I assemble?"))
    return out


def rest_unnamed(clauses: list[tuple[Clause, str]], assign: dict[str, int],
                 detections: DetectionsFile) -> list[Issue]:
    """ "A then B, then the rest" with every named part already ordered: the rest are parts no
    words named, so ask what they are. Not when "the rest" is a reason ("because everything else
    goes around it") or denied ("the rest you won't need")."""
    def asks_rest(c: Clause) -> bool:
        said = ORDER_REST.search(" ".join(c.tokens))
        before = " ".join(c.tokens)[:said.start()].split()[-1:] if said else []
        return (said is not None and c.instr and not c.mentions and c.locator.empty
                and not c.negated and c.tokens[0] not in REASONS
                and not set(c.tokens) & NEGATIONS and not set(before) & _OF_A_PLACE)

    unnamed = [d.id for d in detections.detections if d.id not in assign.values()]
    if not unnamed or not any(asks_rest(c) for c, _ in clauses):
        return []
    return [Issue(IssueCode.UNNAMED_PART, f"You asked for the rest, but I do not know what "
                  f"{ids_phrase(unnamed)} {'are' if len(unnamed) > 1 else 'is'}. "
                  "Please name them.")]


def dropped(earlier: list[str | None], instructed: list[str], assign: dict[str, int],
            left_out: set[int]) -> list[Issue]:
    """ "Assemble the medium gear first, then the small gear." … "Put the pin after the medium
    gear.": a later order that leaves out a part an earlier one asked for, and does not say it
    changes the request ("instead", "actually", "only", …), may have meant to add to it; ask."""
    gone = [n for n in dict.fromkeys(earlier)
            if n is not None and n not in instructed and assign.get(n) not in left_out]
    if not gone or not instructed:
        return []
    return [Issue(IssueCode.AMBIGUOUS_ORDER, f"You asked for the {' and the '.join(gone)} "
                  f"earlier, but your last order is only the {', then the '.join(instructed)}. "
                  "Should I leave it out? Please tell me the whole order.")]


def it_unsaid(order_clauses: list[tuple[Clause, str]]) -> list[Issue]:
    """ "Put it in after the big gear" with no part named before it: the step is placed against
    the big gear, but which part it is was never said; ask rather than plan the anchor alone."""
    for c, _ in order_clauses:
        toks = c.tokens
        if any(placed_it(toks, i) for i in range(len(toks))):
            return [Issue(IssueCode.AMBIGUOUS_REFERENCE, f"Which part do you mean by 'it' in "
                          f"'{' '.join(toks)}'?")]
    return []


def order_checks(order_clauses: list[tuple[Clause, str]], since: list[tuple[Clause, str]],
                 instructed: list[str], name_of: Callable[[Mention], str | None],
                 fits: Callable[[Mention, str], bool]) -> list[Issue]:
    """Every check of the order read against what the words said of it: precedences
    (:func:`broken_precedence`), counts (:func:`miscounted`), a "first" with one part
    (:func:`first_of_one`), rules not read (:func:`unchecked_rule`) and an order asked for and
    not given (:func:`order_unsaid`), the last two over every clause said with the instruction or
    after it."""
    return [*broken_precedence(order_clauses, instructed, name_of, fits),
            *miscounted(order_clauses, instructed, fits), *first_of_one(order_clauses, instructed),
            *unchecked_rule(since), *order_unsaid(since, instructed),
            *it_unsaid(order_clauses)]
