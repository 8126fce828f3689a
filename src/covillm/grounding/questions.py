"""The questions the grounder asks back: which issue leads, and how ids read in a sentence."""

from __future__ import annotations

from collections.abc import Sequence

from covillm.grounding.cues import Issue, IssueCode


def join_ids(ids: Sequence[int]) -> str:
    """``[1, 2, 3]`` → ``"1, 2 and 3"``."""
    ids = list(ids)
    if len(ids) == 1:
        return str(ids[0])
    return ", ".join(str(i) for i in ids[:-1]) + f" and {ids[-1]}"


def ids_phrase(ids: Sequence[int]) -> str:
    """``[4]`` → ``"part 4"``, ``[1, 3]`` → ``"parts 1 and 3"``."""
    return ("parts " if len(ids) > 1 else "part ") + join_ids(ids)


def dedupe(issues: list[Issue]) -> list[Issue]:
    """The issues with repeated questions dropped (first one kept)."""
    seen: set[str] = set()
    out = []
    for i in issues:
        if i.message not in seen:
            seen.add(i.message)
            out.append(i)
    return out


def pending_code(pending: str) -> IssueCode:
    """The code of a fact that stayed unresolved, from the question :mod:`.resolve` wrote."""
    if "points at no part" in pending or pending.startswith("There is no part"):
        return IssueCode.NO_MATCH
    if pending.startswith("You said the"):
        return IssueCode.CONTRADICTION
    if "equally" in pending or "single out" in pending:
        return IssueCode.AMBIGUOUS_LOCATION
    return IssueCode.UNRESOLVED_REFERENCE


def first_issues(issues: Sequence[Issue], n: int = 2) -> list[Issue]:
    """The ``n`` issues to ask about: blocking ones first, then by :attr:`IssueCode.priority`."""
    return sorted(issues, key=lambda i: (not i.blocking, i.code.priority))[:n]
