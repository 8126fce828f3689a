"""Steps said by their place in the order rather than in a list: "pin last, gear 2nd", "start
with the small pin; the big gear goes last".

:func:`positions_clash` finds two clauses that claim one step (asked); :func:`between_ends` puts
the one named part no step was said for between the two ends said.
"""

from __future__ import annotations

from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.language import Mention
from covillm.grounding.locator import Locator
from covillm.grounding.parse import Clause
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
