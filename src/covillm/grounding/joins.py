"""Clauses that belong together, joined before they are read.

An operator often splits one description over two clauses: a place, then the name of the part
there ("the one in the middle, that's the small rectangular pin"); a name, then its place ("the
small round pin, top right"); an instructed place, then its name ("first the biggest part, it is
the big gear"). Each join moves the words onto one clause and marks the other as used
(``listed``, by ``id``), so the reading sees one fact. A few per-clause readings that depend on
the clause only ("Just that, please." is an instruction; "Then top row: ..." a heading) are
settled here too.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

from covillm.grounding.apposition import join_apposed
from covillm.grounding.language import Mention, Remaining
from covillm.grounding.locator import Locator
from covillm.grounding.mentions import NAME_WORDS
from covillm.grounding.parse import Clause
from covillm.grounding.segment import SENTENCE
from covillm.grounding.sorts import all_others_at
from covillm.grounding.vocabulary import VERBS

_SAYS_WHERE = frozenset({"is", "are", "sits", "lies", "sit", "lie", "goes"})
"""Words after a heading's colon that describe where a part is ("Then top row: the medium gear
is on the right"); without one, "then the middle row: the medium gear" is a step."""

_JUST_THAT = frozenset({"just", "only", "that", "this", "it"})


def near_side(loc: Locator) -> None:
    """ "Next to it on the left": left of it (in place)."""
    if loc.relation == "near" and loc.h in ("left", "right") and loc.v is None:
        loc.relation, loc.h = f"{loc.h}of", None


_ORDER_WORDS = frozenset({"then", "before", "after", "finally", "order", "first", "last"})


def describes(c: Clause) -> bool:
    """Whether a clause that reads as an instruction only describes: a numbered step that places a
    part ("2. The big gear is the rightmost part.") or a sort said of how parts lie ("the two gears
    are on the diagonal from top left to bottom right: ...") or a list of places that goes on
    with "then" ("... then the second one from the right is the small pin": the name after
    "is", no part named before it)."""
    if (c.linker and c.tokens[0] == "then" and "is" in c.tokens and len(c.mentions) == 1
            and not c.locator.empty and c.position is None
            and not set(c.tokens) & (VERBS | _ORDER_WORDS - {"then"})):
        at = c.tokens.index("is")
        if at > 0 and c.tokens[at - 1] in ("which", "that", "who"):
            return False  # "then id 2, which is the medium pin": a step, its name said after it
        return not set(c.tokens[:at]) & NAME_WORDS and bool(set(c.tokens[at:]) & NAME_WORDS)
    if not c.linker or c.position is not None or set(c.tokens) & (VERBS | _ORDER_WORDS):
        return False
    if c.list_marker is not None:
        return bool(c.mentions) and not c.locator.empty
    return c.sort is not None


def join_clauses(clauses: list[tuple[Clause, str]], listed: set[int]) -> None:
    """Join the clauses of one message that describe one part (module docstring), in place."""
    join_apposed(clauses, listed)  # "the leftmost one, number 1, the big gear, first"
    for (c, _), (nxt, nopener) in itertools.pairwise(clauses):
        # "assemble the top part in the picture, the small gear", "first the biggest part,
        # it is the big gear": an instructed place, then the name of the part there
        said_after = nopener in (",", ";") or (
            nopener in (".", "!") and nxt.tokens[0] in ("it", "that"))  # "... . It's a X."
        if (said_after and c.instr and not c.mentions and not c.locator.empty
                and len(nxt.mentions) == 1 and nxt.locator.empty and not nxt.instr
                and not nxt.asides
                and (not nxt.linker or nxt.tokens[0] in ("it", "that", "which", "this"))
                and id(c) not in listed and id(nxt) not in listed):
            c.mentions = list(nxt.mentions)
            listed.add(id(nxt))
    for j, ((c, opener), (nxt, nopener)) in enumerate(itertools.pairwise(clauses)):
        # "gear then pin": a bare name right before a "then" clause is instructed too;
        # "#1 (the small gear) and #3 (the pin) please": so is the first of a pair
        bare_id = len(c.tokens) == 1 and c.locator.id is not None  # "3 then 1": ids in turn
        before_then = (nopener == "then" and ((c.mentions and c.locator.empty) or bare_id
                                              or (_bare_item(c) and opener in SENTENCE))
                       and not c.linker and nxt.instr)  # ("big gear bottom right then …")
        pair = (nopener == "and" and c.mentions and not c.linker and not c.instr and nxt.instr
                and nxt.mentions and not nxt.linker)
        named = clauses[j - 1][0] if j > 0 and opener == "," else None
        if (before_then and bare_id and named is not None and len(named.mentions) == 1
                and named.locator.empty and not named.linker):
            named.instr = True  # "the small pin, number five, then ...": the pin, at #5, first
        elif before_then or pair:
            c.instr = True
            k = j
            while before_then and k > 0 and clauses[k][1] in (",", "\n") and _bare_item(
                    clauses[k - 1][0]):
                k -= 1  # "- A (back row, middle) - B (front row, left) - then C": A and B too
                clauses[k][0].instr = True
    for c, _ in clauses:
        near_side(c.locator)
        if describes(c):
            c.instr = False
        if (c.instr and c.tokens[0] == "then" and ":" in c.tokens and c.linker
                and set(c.tokens[c.tokens.index(":") + 1:]) & _SAYS_WHERE
                and not c.locator.empty and c.mentions and c.position is None
                and not set(c.tokens) & VERBS and not {"before", "after"} & set(c.tokens)):
            # "Then top row: the medium gear is on the right": a heading and a description
            # (not "then the big gear which is in the top left corner")
            c.instr = False
        # "Just that, please.": an instruction for the part just named
        words = [t for t in c.tokens if t not in ("please", "one", "part")]
        if (words and set(words) <= _JUST_THAT and set(words) & {"just", "only"}
                and set(words) & {"that", "this", "it"}):
            c.instr = True
        elif ((c.tokens[0] in ("just", "only") or c.tokens[-1] == "only") and c.mentions
              and c.locator.empty and not c.linker):
            c.instr = True  # "Just the small one.", "gears only, medium first"
    for (c, _), (nxt, nopener) in itertools.pairwise(clauses):
        # "the small gear is the other gear, top left": the place said beats "the other"
        if (nopener == "," and c.mentions and c.locator.selectors == (Remaining(),)
                and not nxt.mentions and not nxt.locator.empty and not nxt.instr
                and not nxt.locator.remaining and id(nxt) not in listed):
            c.locator = c.locator.refined_by(nxt.locator)
            listed.add(id(nxt))
    for (c, _), (nxt, nopener) in itertools.pairwise(clauses):
        # "number 1, big gear": an id, then the name of the part there
        if (nopener == "," and not c.mentions and len(c.locator.selectors) == 1
                and c.locator.id is not None and not c.instr and len(nxt.mentions) == 1
                and nxt.locator.empty and not nxt.instr and not nxt.linker
                and id(c) not in listed and id(nxt) not in listed):
            nxt.locator = c.locator
            listed.add(id(c))
    for (c, _), (nxt, nopener) in itertools.pairwise(clauses):
        # "the biggest thing on the table is the big gear, #2": a placed name, then its id (which
        # must agree with the place); "#2 is X, the one next to the big gear": the other way
        id_after = len(nxt.tokens) == 1 and nxt.locator.id is not None and c.locator.id is None
        # "#2 is the medium pin, the one next to the big gear": its place again, to agree
        place_after = (nxt.tokens[:2] in (["the", "one"], ["the", "part"])
                       and c.locator.id is not None and not nxt.locator.empty
                       and nxt.locator.id is None and not nxt.linker)
        if (nopener == "," and len(c.mentions) == 1 and not c.locator.empty and not c.asides
                and not nxt.mentions and (id_after or place_after) and not nxt.instr
                and id(nxt) not in listed and id(c) not in listed):
            c.locator = c.locator.refined_by(nxt.locator)
            c.asides = [*c.asides, *nxt.asides]  # "(#1)" said of the anchor there
            listed.add(id(nxt))
    for (c, _), (nxt, nopener) in itertools.pairwise(clauses):
        # "the small round pin, top right": a name, then its place in a clause of its own
        if (nopener == "," and len(c.mentions) == 1 and c.locator.empty and not c.asides
                and not nxt.mentions and not nxt.locator.empty
                and not nxt.locator.remaining and id(nxt) not in listed
                and id(c) not in listed):
            if nxt.instr and not c.instr and nxt.position is not None:
                nxt.mentions = list(c.mentions)  # "the round pin, bottom left after those":
                listed.add(id(c))  # the place's clause holds the step
            elif not nxt.instr:
                c.locator = nxt.locator
                listed.add(id(nxt))
    for (c, _), (nxt, nopener) in itertools.pairwise(clauses):
        # "then the pin on the left, the big rectangular pin": a short name and its place, then
        # the full name of that part
        if (nopener == "," and len(c.mentions) == 1 and c.mentions[0].size is None
                and not c.locator.empty and _apposed(nxt) and nxt.locator.empty
                and c.mentions[0].noun in (nxt.mentions[0].noun, "*")
                and c.mentions[0].shape in (None, nxt.mentions[0].shape)
                and id(c) not in listed and id(nxt) not in listed):
            c.mentions = list(nxt.mentions)
            listed.add(id(nxt))
    for j, ((c, _), (nxt, nopener)) in enumerate(itertools.pairwise(clauses)):
        # "the one in the middle, that's the small rectangular pin": a place, then its name;
        # "next to the big pin, on its right, is the medium gear": the nearer words refine
        asked_and_told = nopener == "?" and nxt.tokens[0] in ("it", "that", "this") and nxt.linker
        if ((nopener in (",", ";") or asked_and_told)  # "the one at the back? that's the pin"
                and not c.mentions and not c.locator.empty and not c.instr
                and id(c) not in listed and len(nxt.mentions) == 1 and nxt.locator.empty
                and ((nxt.tokens[0] in ("it", "that", "this", "is", "which") and nxt.linker)
                     or _apposed(nxt))):
            nxt.locator = c.locator
            listed.add(id(c))
            before = clauses[j - 1][0] if j > 0 else None
            if (before is not None and clauses[j][1] == "," and before.locator.relation
                    and not before.mentions and not before.instr
                    and id(before) not in listed):
                listed.add(id(before))
                anchor = before.locator.refs[0] if before.locator.refs else None
                if c.locator.relation is not None:  # "next to X, on its right": X's right
                    c.locator.refs = [anchor if isinstance(r, Mention) and r.is_anaphor
                                      and anchor is not None else r
                                      for r in c.locator.refs]
                nxt.locator = before.locator.refined_by(c.locator)  # "right of it, at the top"
                near_side(nxt.locator)  # "next to it, on the right, is Y": right of it
            elif (before is not None and clauses[j][1] == "," and not before.mentions
                  and not before.instr and not before.locator.empty
                  and before.locator.relation is None and id(before) not in listed):
                listed.add(id(before))  # "the part at the back, on its own, is the medium gear"
                nxt.locator = before.locator.refined_by(c.locator)


def _bare_item(c: Clause) -> bool:
    """A part's name, maybe with its place, and nothing else: no verb, no "is", no order word."""
    return (len(c.mentions) == 1 and not c.linker and not c.instr and c.position is None
            and not set(c.tokens) & (VERBS | _ORDER_WORDS))


def _apposed(c: Clause) -> bool:
    """ "the second from the left, the big rectangular pin": a clause that is only one full
    name (its size and noun said), after a place."""
    m = c.mentions[0] if len(c.mentions) == 1 else None
    return (m is not None and not c.linker and not c.instr and not c.asides
            and m.size is not None and m.noun in ("gear", "pin") and not m.unknown
            and c.tokens[0] in ("the", "a", m.size))


_THE = frozenset({"the", "that", "this", "same"})


def the_line_again(parsed: list[list[tuple[Clause, str]]]) -> None:
    """ "Left column, from far to near: A, B, C." … "Assemble the column from near to far": a row
    or column said with no side or number is the last line of that kind named before, in this
    message or an earlier one (in place; nothing changes when none was)."""
    said: dict[str, tuple[str, str | int]] = {}
    for clauses in parsed:
        for c, _ in clauses:
            introduced(c)
            line = c.locator.line
            if line is not None:
                said[line[0]] = line
                continue
            for i, (a, b) in enumerate(itertools.pairwise(c.tokens)):
                of_it = i > 0 and c.tokens[i - 1] in ("of", "in") and c.locator.relation is None
                if a in _THE and b in ("row", "column") and b in said and (
                        (c.instr and not c.mentions and c.locator.empty) or of_it):
                    c.locator.line = said[b]  # "the bottom one of that column is …"
                    c.locator.words.append(f"the {said[b][1]} {b}")
                    break


_A_LINE = frozenset({"a", "one", "two", "three", "four", "five", "six"})


def introduced(c: Clause) -> None:
    """ "On the right there's a column of three pins": a row or column introduced by its side is
    that line (the side names which one), not the part farthest to that side (in place)."""
    loc = c.locator
    if loc.line is not None or loc.relation is not None or loc.id is not None or c.instr:
        return
    for a, b in itertools.pairwise(c.tokens):
        side = loc.h if b == "column" else loc.v if b == "row" else None
        if a in _A_LINE and side in ("left", "right", "top", "bottom") and (
                (loc.v if b == "column" else loc.h) is None and loc.ordinal is None):
            loc.line = (b, side)
            if b == "column":
                loc.h = None
            else:
                loc.v = None
            return


_GOES_ON = frozenset({"and", "then", "also", "afterwards", "afterward", "plus", "next", "add",
                      "after", "addendum", "additionally", "finish", "finally", "lastly"})


def adds_to(clauses: list[tuple[Clause, str]]) -> bool:
    """Whether a message's instruction goes on from the one before rather than replacing it: it
    opens with "and" / "then" / "also" / "after" / "add" ("and then the pin too", "After it small
    gear at the most right", "add the big pin at the end") or says "too" / "also" / "as well" /
    "in addition"."""
    if not clauses:
        return False
    first = clauses[0][0].tokens
    tokens = [t for c, _ in clauses for t in c.tokens]
    marks = [int(t[4:]) for t in tokens if t.startswith("list") and t[4:].isdigit()]
    if marks and marks[0] > 1:
        return True  # "Step 2: #1 after it": the numbered steps go on
    added = any(c.tokens[:1] == ["add"] for c, _ in clauses)  # "Correction: … And add X"
    return added or first[0] in _GOES_ON or bool(set(tokens) & {"too", "also"}) or (
        "as" in tokens and "well" in tokens) or ("in" in tokens and "addition" in tokens)


def continues(clauses: list[tuple[Clause, str]],
              items: Sequence[tuple[Clause, Mention | Locator]]) -> bool:
    """Whether a message's instruction goes on from the one before: it :func:`adds_to` it, its
    first item opens with "then" ("// then the top centre one, small gear"), or it places a part
    before or after all the others ("// the medium pin goes after both")."""
    return adds_to(clauses) or (bool(items) and items[0][0].tokens[0] == "then") or any(
        all_others_at(c.tokens, i) for c, _ in clauses for i in range(len(c.tokens)))
    # ("// the medium pin at the bottom goes after both": after the parts said before)
