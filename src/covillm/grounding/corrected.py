"""A later message that says an earlier part was wrong.

"sm gear far L then med circ pin bottom" … "oops not that one, the circ pin at the top, its sm":
the correction rejects the part named last (*that one*) and names its replacement, so the step of
the rejected part goes to the part the correction places. A correction that names no part and no
place ("I was wrong about one of those two, it is a different size") leaves the request unclear:
the grounder asks instead of planning the words it took back.

Also read here: "not A, it is B" (:func:`replaced`); "swap those", "switch A and B"
(:func:`swapped`); "X ... instead" that only moves a part (:func:`only_moved`); "reorder: do
step 3 first, then step 1" (:func:`step_numbers`, :func:`renumbered`). :func:`revised` applies
them in turn to the order read.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from covillm.grounding.clause_kinds import CORRECTIONS
from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.language import Mention
from covillm.grounding.locator import Locator
from covillm.grounding.order import REVERSED
from covillm.grounding.parse import Clause
from covillm.grounding.resolve import Fact

_THAT_ONE = (("not", "that"), ("not", "this"), ("wrong", "one"), ("not", "it"))
"""Word pairs that reject the part just named: "not that one", "wrong one"."""
_CHANGES = frozenset({"except", "skip", "without", "swap", "switch", "instead", "reverse",
                      "other", "backwards"})
"""Words by which a correction says what it changes without naming a part ("skip #2", "the other
way round"): read elsewhere, never a reason to ask here."""


_OTHER = frozenset({"different", "another"})
"""Words that ask for some other part of a kind without saying which."""


def rejects_last(tokens: Sequence[str]) -> bool:
    """Whether the words reject the part named just before ("oops not that one")."""
    return any(tuple(tokens[i:i + 2]) in _THAT_ONE for i in range(len(tokens) - 1))


def replaced(parsed: list[list[tuple[Clause, str]]], correcting: frozenset[int], since: int,
             facts: list[Fact], instructed: list[str],
             name_of: Callable[[Mention], str | None]) -> list[str]:
    """``instructed`` with the part a later correcting message rejects ("not that one") replaced
    by the one part that message places, when it gives no order of its own (else unchanged)."""
    out = list(instructed)

    def placed_anew(k: int) -> list[str]:  # the parts message k places that the order lacks
        return list(dict.fromkeys(f.component for f in facts if f.msg == k and f.component
                                  and f.component not in out))

    for k in range(1, len(parsed)):  # "sorry, not small gear, it is medium round pin at right"
        rejected = [n for c, _ in parsed[k] if c.negated for m in c.mentions
                    if (n := name_of(m)) in out]
        new = placed_anew(k)
        if k in correcting and len(rejected) == 1 and len(new) == 1:
            out[out.index(rejected[0])] = new[0]
    for k in range(since + 1, len(parsed)):
        clauses = parsed[k]
        if k not in correcting or any(c.instr for c, _ in clauses) or not any(
                rejects_last(c.tokens) for c, _ in clauses):
            continue
        new = placed_anew(k)
        said_before = [name_of(m) for c, _ in parsed[k - 1] for m in c.mentions]
        last = next((n for n in reversed(said_before) if n in out), None)
        if len(new) == 1 and last is not None:
            out[out.index(last)] = new[0]
    return out


def unclear(parsed: list[list[tuple[Clause, str]]], correcting: frozenset[int],
            facts: list[Fact]) -> list[Issue]:
    """A later message that says something was wrong but names no part, no place, no id and no
    new order: what it takes back is unknown, so ask."""
    out: list[Issue] = []
    for k in range(1, len(parsed)):
        clauses = parsed[k]
        other = [m for c, _ in clauses if set(c.tokens) & _OTHER and c.locator.empty
                 for m in c.mentions if m.size is None]
        if other:  # "scratch step 2, use a different pin instead": which one is unsaid
            out.append(Issue(IssueCode.AMBIGUOUS_REFERENCE, f"Which {other[0].text} do you mean "
                             "instead, and where does it lie?"))
            continue
        if k not in correcting or any(f.msg == k for f in facts):
            continue
        words = {t for c, _ in clauses for t in c.tokens}
        if words & CORRECTIONS and not words & {"wrong", "mistake"}:
            continue  # "sorry, I meant ...": a place or a name follows, read by the parser
        if words & _CHANGES or REVERSED.search(" ".join(" ".join(c.tokens) for c, _ in clauses)):
            continue
        if any(c.mentions or not c.locator.empty or c.numbers or c.sort or c.ranks
               or c.position is not None for c, _ in clauses):
            continue
        out.append(Issue(IssueCode.AMBIGUOUS_REFERENCE,
                         "You said something was wrong, but not what to change. Which part is "
                         "it, and where does it lie?"))
    return out


_SWAP = frozenset({"swap", "switch", "exchange", "flip"})
"""Words that exchange two steps of the order: "swap those", "switch the gear and the pin"."""


def swaps(words: str) -> bool:
    """Whether words the parser left unread ask to exchange steps ("switch the big gear"):
    :func:`swapped` reads them."""
    return bool(set(words.split()) & _SWAP)


def swapped(parsed: list[list[tuple[Clause, str]]], since: int, instructed: list[str],
            name_of: Callable[[Mention], str | None]) -> tuple[list[str], list[Issue]]:
    """``instructed`` after "swap those" (two steps: exchanged) or "swap the gear and the pin"
    (those two exchanged), said in a later message than the order; a swap that does not say
    which two steps is asked."""
    out = list(instructed)
    for k in range(since + 1, len(parsed)):
        words = {t for c, _ in parsed[k] for t in c.tokens}
        if not words & _SWAP:
            continue
        names = list(dict.fromkeys(n for c, _ in parsed[k] for m in c.mentions
                                   if (n := name_of(m)) in out))
        if len(names) == 2:
            i, j = out.index(names[0]), out.index(names[1])
            out[i], out[j] = out[j], out[i]
        elif not names and len(out) == 2 and not any(c.mentions for c, _ in parsed[k]):
            out.reverse()  # "swap those", "switch them round" (not "swap one with the pin")
        else:
            return instructed, [Issue(IssueCode.AMBIGUOUS_ORDER,
                                      "Which two steps should I swap?")]
    return out, []


def only_moved(instr_msgs: list[tuple[int, list[tuple[Clause, Mention | Locator]]]],
               parsed: list[list[tuple[Clause, str]]], facts: list[Fact],
               name_of: Callable[[Mention], str | None]) -> list[Issue]:
    """ "medium gear at the back left, then the big round pin // actually use the medium gear on
    the back right instead": a last order that says "instead" and whose steps all name parts the
    order before it holds only moves them (a new place), so it is dropped from ``instr_msgs``
    and the order before it stands. A place said relative to a part (``"in front of it"``)
    before the move may have meant the old place: each is asked."""
    if len(instr_msgs) < 2:
        return []
    k, items = instr_msgs[-1]
    words = {t for c, _ in parsed[k] for t in c.tokens}
    names = [name_of(m) for _, m in items if isinstance(m, Mention)]
    before = [n for _, m in instr_msgs[-2][1] if isinstance(m, Mention) and (n := name_of(m))]
    if not ("instead" in words and names and all(n in before for n in names)
            and len(set(names)) < len(set(before))):
        return []
    instr_msgs.pop()
    return [Issue(IssueCode.AMBIGUOUS_LOCATION, f"You moved a part that '{f.locator.text}' was "
                  f"said from. Where is the {f.component}?")
            for f in facts if f.msg < k and f.locator.relation is not None]


def revised(parsed: list[list[tuple[Clause, str]]], correcting: frozenset[int], since: int | None,
            facts: list[Fact], instructed: list[str], name_of: Callable[[Mention], str | None],
            issues: list[Issue]) -> list[str]:
    """The order after the later messages that revise it (:func:`replaced`, :func:`swapped`),
    given the message of the order (``since``; ``None`` when there is none); what cannot be read
    goes to ``issues`` (:func:`unclear` too)."""
    if since is not None:  # "... // oops not that one, the pin at the top", "// swap those"
        instructed = replaced(parsed, correcting, since, facts, instructed, name_of)
        for k in range(since + 1, len(parsed)):  # "// reorder: step 3 first, then 1, then 2"
            if steps := step_numbers(parsed[k]):
                instructed, step_issues = renumbered(instructed, steps)
                issues.extend(step_issues)
        instructed, swap_issues = swapped(parsed, since, instructed, name_of)
        issues.extend(swap_issues)
    issues.extend(unclear(parsed, correcting, facts))
    return instructed


def step_numbers(clauses: list[tuple[Clause, str]]) -> list[int]:
    """The steps a message refers to by number, in the order said ("reorder: do step 3 first,
    then step 1, then step 2" → 3, 1, 2), when it names no part; else none."""
    if any(c.mentions or c.locator.id is not None for c, _ in clauses):
        return []
    return [c.list_marker for c, _ in clauses if c.list_marker is not None]


def renumbered(instructed: list[str], steps: list[int]) -> tuple[list[str], list[Issue]]:
    """``instructed`` in the order of its step numbers said later: all of them, or one first
    ("do step 3 first") with the rest as they were; other numbers are asked."""
    n = len(instructed)
    if sorted(steps) == list(range(1, n + 1)):
        return [instructed[i - 1] for i in steps], []
    if len(steps) == 1 and 1 <= steps[0] <= n:
        first = instructed[steps[0] - 1]
        return [first, *(x for x in instructed if x != first)], []
    return instructed, [Issue(IssueCode.AMBIGUOUS_ORDER, "Which steps do you mean, and in which "
                              "order? The steps are " + ", ".join(
                                  f"{i} ({x})" for i, x in enumerate(instructed, 1)) + ".")]
