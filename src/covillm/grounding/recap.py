"""A recap: the operator sums up what they just said ("…. So that's 4, 3, 2, right?").

A careful operator repeats the plan in short at the end of a message: the ids in turn ("So 4,
1, 3."), the names in short ("So big gear, then medium gear."), or only the kinds ("So the
gear, then the rectangular pin."). Read as more instructions, a recap names every part twice.
Read as what it is, it is a check: the plan found in the words before it must be the plan it
sums up, step for step.

A recap is a sentence that starts with "so" after at least one other sentence of the same
message. :func:`without_recaps` takes it out; :func:`confirms` says whether it sums up a plan:
``True`` when every step is said, in turn (an id is that step's detection; a name or a short
name fits that step's part), ``False`` when it says something else, ``None`` when it cannot be
checked (no id or name in it, or as many ids or names as there are steps neither).
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Sequence

from covillm.grounding.cues import Grounding, Issue, IssueCode
from covillm.grounding.language import Mention
from covillm.grounding.parse import Clause

_SENTENCES = re.compile(r"(?<=[.!?])\s+")
_RECAP = re.compile(r"^(?:so|to\s+sum\s+up|in\s+short|summing\s+up)\b[\s,:]*", re.IGNORECASE)


def without_recaps(message: str, placed: Callable[[str], bool] = lambda _: False
                   ) -> tuple[str, list[str]]:
    """``message`` without its recap sentences, and the recaps (oldest first). A "so" sentence
    that ``placed`` (says where a part lies, beyond its id) adds to the words: it stays."""
    sentences = [s for s in _SENTENCES.split(message.strip()) if s]
    body: list[str] = []
    recaps: list[str] = []
    for s in sentences:
        said = _RECAP.sub("", s, count=1)
        if body and said != s and not placed(said):
            recaps.append(said)
        else:
            body.append(s)
    return " ".join(body), recaps


def confirms(ids: Sequence[int], mentions: Sequence[Mention], steps: Sequence[tuple[str, int]],
             fits: Callable[[Mention, str], bool]) -> bool | None:
    """Whether a recap that says ``ids`` and ``mentions`` (in turn) sums up ``steps``
    (module docstring)."""
    said = False
    if ids:
        if len(ids) != len(steps):
            return None if len(ids) < len(steps) else False
        if list(ids) != [d for _, d in steps]:
            return False
        said = True
    named = [m for m in mentions if m.noun is not None or m.size is not None]
    if named:
        if len(named) != len(steps):
            return None if not said else True
        if not all(fits(m, name) for m, (name, _) in zip(named, steps, strict=True)):
            return False
        said = True
    return True if said else None


def said_in(clauses: Sequence[Clause]) -> tuple[list[int], list[Mention]]:
    """The ids (overlay numbers) and the part mentions of a recap's clauses, in turn."""
    ids: list[int] = []
    mentions: list[Mention] = []
    for c in clauses:
        for t in c.tokens:
            got = _ID.fullmatch(t)
            if got:
                ids.append(int(got.group(1)))
        mentions.extend(c.mentions)
    return ids, mentions


_RECAP_MAY_ANSWER = frozenset({IssueCode.NO_INSTRUCTION, IssueCode.AMBIGUOUS_ORDER})
_ID = re.compile(r"(?:id)?(\d{1,2})")


def places_in(clauses: Sequence[Clause]) -> bool:
    """Whether clauses say where a part lies by more than its id."""
    return any(not c.locator.empty and c.locator.id is None for c in clauses)


def grounded_with_recaps(ground: Callable[[Sequence[str]], Grounding],
                         clauses: Callable[[str], Sequence[Clause]],
                         fits: Callable[[Mention, str], bool],
                         messages: Sequence[str]) -> Grounding:
    """Ground ``messages`` reading their recaps as checks (module docstring).

    Each message's recaps are checked against the plan of the messages up to it, their recaps
    taken out; a recap that sums up another plan is asked about. When the last message's recaps
    confirm its plan, that plan stands; otherwise (nothing to check, or no plan without them)
    the messages are read whole, the recaps as words like any other (only when the plan without
    them lacks an order: a recap says nothing else the words before it did not)."""
    read: dict[str, Sequence[Clause]] = {}  # each recap parsed once

    def parsed(text: str) -> Sequence[Clause]:
        if text not in read:
            read[text] = clauses(text)
        return read[text]

    split = [without_recaps(m, lambda text: places_in(parsed(text))) for m in messages]
    if not any(r for _, r in split):
        return ground(messages)
    bodies = [b for b, _ in split]
    last: Grounding | None = None
    for k, (_, recaps) in enumerate(split):
        if not recaps:
            continue
        got = ground(bodies[:k + 1])
        if not got.ok:
            if k == len(split) - 1 and got.code not in _RECAP_MAY_ANSWER:
                return got  # the recap only repeats: it answers no question but an order's
            last = None
            continue
        verdicts = [confirms(*said_in(parsed(r)), got.steps, fits) for r in recaps]
        if False in verdicts:
            said = "; ".join(recaps)
            plan = ", then ".join(f"the {n} (part {d})" for n, d in got.steps)
            issue = Issue(IssueCode.CONTRADICTION,
                          f"You summed up the plan as '{said}', but I read it as {plan}. "
                          "Which is right?")
            cues = dataclasses.replace(got.cues, issues=(*got.cues.issues, issue))
            return Grounding(cues=cues, question=issue.message, code=issue.code)
        last = got if all(v is True for v in verdicts) else None
    if last is not None and split[-1][1]:
        return last
    return ground(messages)
