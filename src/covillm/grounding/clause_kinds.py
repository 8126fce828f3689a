"""What one clause is, read from its tokens alone: a correction ("sorry, I mean …"), a dismissal
("the other two are not needed", "Verify seating"), a bare step ("Install second."), an object
"it" ("… put it"), and the small helpers the reading shares (two names of one part merged, the
part an ordinal named).
"""

from __future__ import annotations

from collections.abc import Sequence

from covillm.grounding.language import Mention
from covillm.grounding.mentions import NOUNS
from covillm.grounding.parse import Clause
from covillm.grounding.resolve import Fact
from covillm.grounding.segment import SENTENCE
from covillm.grounding.vocabulary import LINKERS, ORDINALS, VERBS, PluralNoun


def told_by_ordinal(k: int, facts: list[Fact]) -> Mention | None:
    """ "the third one" with nothing else said: the one part a fact placed by the rank ``k``
    ("the third part of the top row is ..."), if exactly one fact did."""
    told = [f.mention for f in facts if f.locator.ordinal is not None
            and f.locator.ordinal[0] == k and not f.mention.unknown]
    return told[0] if len(told) == 1 else None


def first_index(tokens: list[str], words: set[str]) -> int:
    return next((i for i, t in enumerate(tokens) if t in words), len(tokens))


def merge_mentions(a: Mention, b: Mention) -> Mention | None:
    """One mention from two names of the same part, when no attribute disagrees."""
    out = Mention()
    for attr in ("size", "shape", "noun"):
        x, y = getattr(a, attr), getattr(b, attr)
        if attr == "noun" and "*" in (x, y):
            x, y = (None if x == "*" else x), (None if y == "*" else y)
        if x is not None and y is not None and x != y:
            return None
        setattr(out, attr, x if x is not None else y)
    if out.noun is None or out.noun in ("it", "it2", "them"):
        return None
    return out


CORRECTIONS = frozenset({"mean", "meant", "sorry", "rather", "actually", "correction", "wait",
                         "oops", "instead", "scratch"})
"""Words that take back the place just said: "top left, sorry, I mean bottom left"."""


CORRECTING = CORRECTIONS | {"no", "not", "wrong", "change", "changed", "mistake", "typo", "nope",
                            "but", "correct", "corrected", "fix"}
"""Words a message uses to say it corrects what was said before."""


def corrects(tokens: list[str]) -> bool:
    return any(t in CORRECTIONS for t in tokens[:3])


_NEED = {"need", "needed", "want", "wanted", "required", "necessary", "use", "used", "touch"}


_CHECKS = frozenset({"verify", "check", "confirm", "inspect", "ensure"})
_WHERE = frozenset({"on", "in", "there", "where", "here", "untouched"})


def dismissal(tokens: list[str]) -> bool:
    """ "The other two are not needed", "the rest you don't need", "Verify seating", "the pins
    stay on the table": says nothing to plan."""
    if tokens and tokens[0] in _CHECKS and not set(tokens) & NOUNS:
        return True
    if any(t in ("stay", "stays") or (t in ("remain", "remains") and nxt in _WHERE)
           for t, nxt in zip(tokens, [*tokens[1:], ""], strict=True)):
        return True  # "the pins stay on the table for the next shift"
    return any(t in ("not", "don't", "dont", "no", "never") for t in tokens) and any(
        t in _NEED for t in tokens) and not any(t in ("assemble", "install", "insert", "put")
                                                for t in tokens)


def object_it(tokens: list[str]) -> bool:
    """Whether "it" is the object after the clause's last part noun ("... put it"), not "it is"."""
    last = max((i for i, t in enumerate(tokens) if t in NOUNS), default=-1)
    return any(t == "it" and (i + 1 == len(tokens) or tokens[i + 1] not in LINKERS)
               and tokens[i - 1] not in _ANCHORING
               for i, t in enumerate(tokens) if i > last >= 0)


_ANCHORING = frozenset({"near", "leftof", "rightof", "above", "below", "opposite", "behind",
                        "between", "of", "beside", "from", "to", "under", "over"})
"""Words after which "it" is a relation's anchor ("near it on the right"), not an object."""


STEP_WORDS = frozenset({"first", "next", "last", *ORDINALS})
"""The words that say a step by themselves ("first", "second", "last")."""


def bare_step(tokens: list[str], nxt: tuple[Clause, str] | None) -> bool:
    """ "Install first.", "Second.", "put in last": a step word (after a verb, or a sentence of its
    own) and no object: the step of the part just named."""
    if (len(tokens) in (4, 5) and tokens[0] in ("that", "this", "it") and tokens[1:3] == [
            "is", "the"] and tokens[3] in STEP_WORDS and tokens[4:] in ([], ["piece"], ["part"],
                                                                        ["one"], ["step"])):
        return True  # "..., that is the second piece": the step of the part just named
    words = [t for t in tokens if t not in ("please", "in", "it")]
    step = bool(words) and (words[-1] in STEP_WORDS)
    if len(words) == 1:
        return step and (nxt is None or nxt[1] in SENTENCE)
    return step and len(words) == 2 and words[0] in VERBS


def lead_item(order_clauses: list[tuple[Clause, str]], at: int) -> Mention | None:
    """ "the big gear in the top right corner then the small pin bottom left": the clause just
    before an order that opens with "then" is its first step when it is a bare item, one part's
    name and place with no "is" and no instruction of its own (a statement, "the gear is the
    leftmost; then the pin", leaves the first step unsaid)."""
    if at <= 0:
        return None
    c, opener = order_clauses[at - 1]
    if at >= 2 and not c.mentions and not c.locator.empty and opener == ",":
        c, opener = order_clauses[at - 2]  # "small gear, far left. then ...": the place's item
    elif (at >= 2 and c.linker and c.tokens[0] in ("that", "it", "this") and len(c.mentions) == 1
          and c.locator.empty and opener == ","):
        # "just the pin in the top right corner, that's the big circular pin, then ...": the
        # place said before, by the name said after it
        b, b_opener = order_clauses[at - 2]
        if b.linker or b.instr or b.locator.empty or b_opener == "then":
            return None
        return c.mentions[0]
    if c.instr or c.linker or c.locator.empty or opener == "then":
        return None
    if len(c.mentions) == 2 and merge_mentions(*c.mentions) is not None:
        return c.mentions[1]  # "the lone pin on the left (medium rectangular pin), then ..."
    return c.mentions[0] if len(c.mentions) == 1 else None


_GO = frozenset({"it", "that", "this", "ahead", "now", "please", "on", "then", "go", "proceed",
                 "assemble", "install", "insert", "do", "start", "begin", "build", "mount"})


def go_ahead(c: Clause) -> bool:
    """ "Go.", "Go ahead, assemble it.", "Do it now please": an instruction with no part or
    place of its own, for the one part the words named."""
    return c.instr and not c.mentions and c.locator.empty and not c.numbers and bool(
        c.tokens) and set(c.tokens) <= _GO


REASONS = frozenset({"because", "since", "cause", "as", "so"})
"""Words that open a reason, not a step: "it goes on first, because everything else is built
around it"."""
NEGATIONS = frozenset({"not", "don't", "dont", "doesn't", "won't", "wont", "never", "no"})
"""Words that deny what the clause says: "the rest you don't need"."""


_FILLERS = frozenset({"only", "just", "please", "thanks", "thx", "ok", "okay", "that's", "all",
                      "done", "go", "that", "this", "one", "part", "piece", "time", "nothing",
                      "else"})
"""Words that may stand around a bare listing without making it a description."""


def bare_listing(parsed: Sequence[Sequence[tuple[Clause, str]]]) -> list[Clause]:
    """ "#7 sm gear, #4 med rect pin", "sm gear #3 only": a message that only lists parts, each
    named and placed with no "is" and no verb, when no message before it gives an instruction, is
    the instruction, in the listing's order (or by a sort said after it, "... - big to small");
    a later message may add to it ("// also the small gear at the end"). One part needs "only"
    or "just" ("just the lg gear, #1"), or a later message ("the gear at the back right // it's
    a small one", "med circ pin on the right // also the big rect pin 5 before it"). Returns the
    clauses to read as instructions (none when no message is such a list)."""
    for k, clauses in enumerate(parsed):
        items = _listed(clauses, k + 1 < len(parsed))
        if items:
            return items
        if any(c.instr or c.position is not None or c.sort for c, _ in clauses):
            return []  # an instruction said first: a listing after it is no order of its own
    return []


def _listed(clauses: Sequence[tuple[Clause, str]], one_ok: bool) -> list[Clause]:
    """The items of a message that is only a bare listing (:func:`bare_listing`), else none."""
    def sort_only(c: Clause) -> bool:  # "lg gear top L, med gear center, ... - big to small",
        return not c.mentions and c.locator.empty and (bool(c.sort) or set(c.tokens) <= {
            "in", "this", "that", "the", "same", "order", "please"})  # "... this order"
    if any((c.instr or c.position is not None or c.sort) and not sort_only(c)
           for c, _ in clauses):
        return []
    only = bool({t for c, _ in clauses for t in c.tokens} & {"only", "just"})
    items: list[Clause] = []
    for c, _ in clauses:
        linked = c.linker and (not only or bool(set(c.tokens) & (LINKERS - {":"})))
        # (a colon labels, "object 2: tiny gear", but "just one part: X" asks for X)
        if any(isinstance(t, PluralNoun) for t in c.tokens) and not c.linker:
            continue  # "two small gears at the bottom": a group said, neither step nor blocker
        named = len(c.mentions) == 1 and not c.mentions[0].unknown and not linked and (
            not c.negated)
        if named and c.locator.line is not None:
            return []  # ("front row uh left one medium gear ...": a row's parts, read by it)
        if named and (only or not c.locator.empty):
            items.append(c)  # ("just one part: the medium rectangular pin, number 4")
        elif not sort_only(c) and not (items and not c.mentions) and (
                c.mentions or not set(c.tokens) <= _FILLERS | {"the"}):
            return []
    return items if len(items) >= 2 or (items and (only or one_ok)) else []
