"""What a mention names: its catalog part (:meth:`Mentioning._canonical`), the named parts it
fits, "the smaller gear" of two, the part "that pin" refers back to, and two extremes said of one
part that pick two parts. Shared by the reading steps of
:class:`~covillm.grounding.grounder.Grounder`.
"""

from __future__ import annotations

from covillm.grounding import spatial
from covillm.grounding.cues import Issue, IssueCode
from covillm.grounding.language import Extreme, Mention
from covillm.grounding.locator import Locator
from covillm.grounding.order import Ordering
from covillm.grounding.resolve import pick_ids
from covillm.grounding.vocabulary import Comparative, Vocabulary


class Mentioning(Ordering):
    """The mention look-ups of the reading steps."""

    vocab: Vocabulary
    tol: float
    margin: float
    _names: set[str]
    _attrs: dict[str, tuple[str, str | None, str]]

    def _canonical(self, m: Mention) -> str | None:
        if m.unknown or m.noun is None or m.size is None or isinstance(m.size, Comparative):
            return None  # "the smaller gear" compares two named parts (Grounder._compared)
        if m.noun == "pin" and m.shape is None:
            return None
        # "the big circular one": only pins have a shape
        noun = "pin" if m.noun == "*" and m.shape is not None else m.noun
        name = self.vocab.component_name(m.size, m.shape, noun)
        return name if name in self._names else None

    def _fits(self, m: Mention, name: str) -> bool:
        noun, shape, size = self._attrs[name]
        # a gear's name has no shape ("round gear" is the gear), but "the round one" is a pin
        return (m.noun in (noun, "*") and (m.size is None or m.size == size)
                and (m.shape is None or (noun == "gear" and m.noun != "*") or m.shape == shape))

    def _compared(self, m: Mention, full: list[str]) -> tuple[str | None, Issue | None]:
        """ "The smaller gear", "the bigger of the two": of exactly two named parts of that kind,
        the one with the smaller (bigger) top face in the catalog."""
        kind = Mention(shape=m.shape, noun=m.noun)
        fits = [n for n in full if self._fits(kind, n)]
        if len(fits) != 2:
            return None, Issue(
                IssueCode.AMBIGUOUS_REFERENCE,
                f"'the {'smaller' if m.size == 'small' else 'bigger'} {kind.text}' compares two "
                f"parts, but you named {len(fits)} that fit. Which one do you mean?")
        area = {n: self._footprint(n) for n in fits}
        a, b = sorted(fits, key=lambda n: area[n])
        if area[a] == area[b]:
            return None, Issue(IssueCode.AMBIGUOUS_REFERENCE,
                               f"The {a} and the {b} are the same size. Which one do you mean?")
        return (a if m.size == "small" else b), None

    def _two_extremes(self, a: Locator, b: Locator, points: list[spatial.Point]) -> Issue | None:
        """ "The one farthest from me, on the west edge": two extremes said of one part must
        pick the same part when each picks one (a corner is read only when one of them ties)."""
        sa, sb = a.selectors, b.selectors
        if not (len(sa) == len(sb) == 1 and isinstance(sa[0], Extreme)
                and isinstance(sb[0], Extreme) and sa[0].side.axis != sb[0].side.axis):
            return None
        ia = pick_ids(sa[0], points, self.tol, self.margin)
        ib = pick_ids(sb[0], points, self.tol, self.margin)
        if len(ia) == 1 and len(ib) == 1 and ia != ib:
            return Issue(IssueCode.CONTRADICTION,
                         f"'{a.text}' is part {ia[0]}, but '{b.text}' is part {ib[0]}. Which part "
                         "do you mean?")
        return None

    def _latest(self, m: Mention, seen: list[Mention]) -> Mention:
        """ "that pin": the part named last that ``m`` fits (``m`` itself when none does)."""
        for x in reversed(seen):
            name = self._canonical(x)
            if name is not None and self._fits(m, name):
                return x
        return m
