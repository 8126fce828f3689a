"""The clause parser: one clause's canonical tokens → part mentions, a locator and order marks.

A clause holds part *mentions* (``[size] [shape] noun``) and a *locator* (sides, corners,
extremes, ordinals "second from the left", rows and columns, relations to another named part,
size ranks, ids drawn on the overlay). Mentions in a clause with an instruction verb or ordering
word ("assemble", "first", "then", "before", a numbered list) are the instruction.
"""

from __future__ import annotations

from dataclasses import dataclass

from covillm.grounding import clock
from covillm.grounding.grammar import TRIGGERS, selector_at
from covillm.grounding.language import (
    Mention,
    Ordinal,
    RelationKind,
    Remaining,
    RowMember,
    Side,
    Superlative,
)
from covillm.grounding.locator import Locator
from covillm.grounding.mentions import NOUNS, SHAPES, SIZES, MentionReader
from covillm.grounding.sorts import OTHERS, SIZE_ENDS, all_others_at, sort_phrase_at, start_side_at
from covillm.grounding.tokens import ALONE, PICTURE_MIDDLE
from covillm.grounding.vocabulary import (
    LINKERS,
    ORDINALS,
    UNKNOWN_PART_WORDS,
    UNKNOWN_SHAPE_WORDS,
    UNKNOWN_SIZE_WORDS,
    VERBS,
)

DIRS = {"left", "right", "top", "bottom", "middle"}
RELS = frozenset(k.value for k in RelationKind)
_SIZE, _SHAPE, _NOUN = SIZES, SHAPES, NOUNS
GENERIC = {"one", "other", "rest", "remaining", "another"}
REL_TEXT = {k.value: k.words for k in RelationKind}


_COUNTED = frozenset({"those", "these", "all"})
"""Words after which a number counts parts ("just those 3") rather than naming one."""
_RELATIVE = frozenset({"what"})
"""A pronoun that opens a relative clause after a part's name ("the big pin what is behind it",
said for "which"; "which is big" stays a linker that names the part's size)."""

@dataclass
class Clause:
    tokens: list[str]
    mentions: list[Mention]
    locator: Locator
    instr: bool
    linker: bool
    position: str | int | None  # "first" | "last" | k (1-based)
    after_swap: bool  # "X after Y" within the clause
    before_next: bool  # "before X, ...": X comes after the next item
    list_marker: int | None
    unknown_words: list[str]
    asides: list[tuple[Mention, Locator]]
    numbers: list[int]
    last: Mention | None  # the last part named in the clause, reference or not
    negated: bool = False
    sort: str | None = None  # "(from) right to left", "big to small": the side or size it starts
    ranks: tuple[int, ...] = ()  # every ordering word in turn: "the third one first" → (3, 1)
    place_negated: bool = False  # "the gear that is not on the left": the place is excluded
    relative_to: str | None = None  # "X ... before it" / "after it": X's step against the part
    # named just before the clause




_PLACE_NOUNS = frozenset({"edge", "side", "corner", "end", "half", "quadrant", "area", "region",
                          "zone", "sector"})
"""Nouns of a place: the word before one names where, and an unknown one is a place unread."""
_NOT_PLACE = frozenset({"same", "other", "opposite", "one", "far", "near", "whole", "entire",
                        "two", "three", "four", "both", "very"})


class ClauseParser(MentionReader):
    """Reads one clause left to right (see the module docstring)."""

    def __init__(self, tokens: list[str]) -> None:
        self.t = tokens
        self.i = 0
        self.loc = Locator()
        self.mentions: list[Mention] = []
        self.position: str | int | None = None
        self.instr = False
        self.linker = False
        self.after_swap = False
        self.before_next = False
        self.list_marker: int | None = None
        self.unknown: list[str] = []
        self.asides: list[tuple[Mention, Locator]] = []
        self.numbers: list[int] = []
        self.last: Mention | None = None
        self.sort: str | None = None
        self._quantified = False  # an instruction so far only by "all"/"everything"
        self.ranks: list[int] = []
        self.place_negated = False
        self.relative_to: str | None = None

    def parse(self) -> Clause:
        loc = self.loc
        negated = self.at() in ("not", "rather", "instead", "except")
        while self.i < len(self.t):
            t = self.at()
            if t == "(":
                self._aside()
                loc = self.loc
            elif t == ")":
                self.i += 1
            elif t.startswith("list") and t[4:].isdigit():
                self.list_marker = int(t[4:])
                self.instr = True
                self.i += 1
            elif t.startswith("id") and t[2:].isdigit():
                loc.id = int(t[2:])
                loc.words.append(f"part {loc.id}")
                self.i += 1
            elif t in RELS and not (t == "near" and self.at(1) == "last"):
                self._relation(t)
            elif (t in DIRS | SIZE_ENDS and self._sort_phrase()) or (
                    t in TRIGGERS and self._selector()):
                pass
            elif t in ("clockwise", "counterclockwise", "anticlockwise"):
                # "clockwise from the top left": an ordering; its start is not a place
                self.instr = True
                self.sort = t
                self.i += 1
                while self.at() in {"from", "the", "at", "starting", "start", "with"} | DIRS:
                    self.i += 1
            elif t in ORDINALS or t == "last":
                self._ordinal()
            elif (t in ("group", "cluster") and self.at(-1) in ("the", "that", "this")) or t in (
                    "clustered", "grouped", "bunched"):
                loc.cluster = True  # "in the cluster": all but the part by itself
                loc.words.append("the group")
                self.i += 1
            elif t == PICTURE_MIDDLE:
                loc.h = loc.v = "middle"
                loc.picture = True
                loc.words.append("the centre of the picture")
                self.i += 1
            elif t == ALONE:
                loc.isolated = True
                loc.words.append("by itself")
                self.i += 1
            elif t in ("biggest", "smallest"):
                loc.size = (t == "biggest", 1)
                loc.words.append(t)
                self.i += 1
            elif clock.hour_of(t) is not None:
                self.loc.clock = clock.hour_of(t)  # "the part at three o'clock"
                self.loc.words.append(f"{self.loc.clock} o'clock")
                self.i += 1
            elif t in DIRS:
                self._direction()
            elif t.isdigit() and (self.at(1) in LINKERS or self.at(-1) in LINKERS
                                  or self.at(-1) in ("=", ":", "->") or (
                                      self.i == 0 and self.at(1) in ("the", "a", "an"))):
                loc.id = int(t)
                loc.words.append(f"part {loc.id}")
                self.i += 1
            elif t.isdigit():
                if len(t) <= 2 and self.at(-1) not in _COUNTED:  # "work order 4471", "just
                    self.numbers.append(int(t))  # those 3" name no part
                self.i += 1
            elif t in _SIZE | _SHAPE | _NOUN or t in UNKNOWN_PART_WORDS or (
                t in UNKNOWN_SHAPE_WORDS | UNKNOWN_SIZE_WORDS
            ):
                m = self.mention()
                if m is None:
                    self.i += 1
                    if t in UNKNOWN_SHAPE_WORDS | UNKNOWN_SIZE_WORDS:
                        self.unknown.append(t)
                else:
                    self.mentions.append(m)
                    self.last = m
            elif t == "after" and self.at(-1) in ("part", "one", "piece") and self.at(1) in (
                    "it", "that", "this") and not self.mentions:
                self.unknown.append("the part after it")  # a place the words do not fix
                self.i += 2
            elif t == "from" and self._sort_from_side():
                pass
            elif t in ("before", "after") and all_others_at(self.t, self.i):
                # "X goes after all of them", "before both": X is the last (first) step
                self.position = "last" if t == "after" else "first"
                self.instr = True
                while self.i + 1 < len(self.t) and self.t[self.i + 1] in OTHERS:
                    self.i += 1
                self.i += 1
            elif t in ("before", "after"):
                # "X after Y": Y first; "after X, Y" keeps the text order; "before X, Y": Y first
                if self.mentions or self.loc.remaining:
                    self.after_swap = t == "after"
                elif t == "before":
                    self.before_next = True
                if self.mentions and self.at(1) in ("it", "that", "this") and self.at(2) in (
                        "", ".", ","):
                    self.relative_to = t  # "the medium gear has to come before it"
                self.instr = True
                self.i += 1
            elif t == "finally":
                self.position = "last"
                self.instr = True
                self.i += 1
            elif t in ("not", "never") and self.i > 0 and self._place_follows():
                self.place_negated = True  # "the gear that is not on the left"
                self.i += 1
            elif t in ("all", "everything") and not self.instr:
                self.instr = self._quantified = True
                self.i += 1
            elif t == ":" and self._quantified and not self.mentions:
                # "Everything on the right side: A at the top, B below it": a heading that
                # describes, not an instruction (but "all three gears: ..." names the group)
                self.instr = self._quantified = False
                self.linker = True
                self.i += 1
            elif t == "then" or t in VERBS or t in ("order", "all", "everything"):
                self.instr = True
                self._quantified = False
                self.i += 1
            elif t in LINKERS:  # (not "the big pin what is behind it": a relative clause)
                self.linker = self.linker or not (self.mentions and self.at(-1) in _RELATIVE)
                self.i += 1
            else:
                if (self.at(1) in _PLACE_NOUNS and self.at(-1) in ("the", "a") and t.isalpha()
                        and t not in _NOT_PLACE):
                    self.unknown.append(f"the {t} {self.at(1)}")  # "on the west edge": unread
                self.i += 1
        loc.rank_within_side()
        return Clause(self.t, self.mentions, self.loc, self.instr, self.linker, self.position,
                      self.after_swap, self.before_next, self.list_marker, self.unknown,
                      self.asides, self.numbers, self.last, negated, self.sort,
                      tuple(self.ranks), self.place_negated, self.relative_to)

    def _sort_from_side(self) -> bool:
        """A group's start said alone (:func:`~covillm.grounding.sorts.start_side_at`)."""
        got = start_side_at(self.t, self.i)
        if got is None:
            return False
        self.instr, self.sort = True, got[0]
        self.i += got[1]
        return True

    def _place_follows(self) -> bool:
        """Whether a place comes right after the cursor's "not" ("not on the left")."""
        j = self.i + 1
        while self.at(j - self.i) in ("on", "at", "in", "the", "to"):
            j += 1
        return self.at(j - self.i) in DIRS or self.at(j - self.i) in RELS

    def _selector(self) -> bool:
        """A selector phrase the grammar (:mod:`covillm.grounding.grammar`) reads at the cursor."""
        got = selector_at(self.t, self.i)
        if got is None:
            return False
        sels, n = got
        if any(isinstance(sel, Ordinal) for sel in sels) and self.at(n) in ("to", "towards"):
            return False  # "the pins first from left to right": a sort, not "1st from left"
        loc = self.loc
        for sel in sels:
            if isinstance(sel, Ordinal):
                loc.ordinal = (sel.k, sel.side.value)
            elif isinstance(sel, Superlative):
                loc.size = (sel.largest, sel.k)
            elif isinstance(sel, Remaining):
                loc.remaining = True
            elif isinstance(sel, RowMember):
                loc.line = (sel.axis, sel.line)
        loc.words.append(" ".join(self.t[self.i:self.i + n]))
        self.i += n
        return True

    def _relation(self, t: str) -> None:
        loc = self.loc
        self.i += 1
        loc.relation = t
        loc.words.append(REL_TEXT[t])
        refs = [self.ref()]
        if t == "between" and (refs[0] is None or (isinstance(refs[0], Mention)
                                                    and refs[0].noun == "them")):
            # "between them", "the one in between": between the two parts named just before
            refs = [Mention(noun="it2"), Mention(noun="it")]
        elif t == "between":
            if self.at() in ("&", "and"):
                self.i += 1
            refs.append(self.ref())
        loc.refs = [r for r in refs if r is not None]
        self.last = next((r for r in reversed(loc.refs) if isinstance(r, Mention)), self.last)
        if (t in ("above", "below") and loc.refs and self.at() == "to" and self.at(1) == "the"
                and self.at(2) in ("left", "right")):
            loc.relation = f"{t}{self.at(2)}"  # "below it to the left": below and left of it
            loc.words[-1] = REL_TEXT[loc.relation]
            self.i += 3
        if not loc.refs and t in ("above", "below"):
            loc.relation = None  # "the pin below": at the bottom
            loc.v = "top" if t == "above" else "bottom"
        elif not loc.refs and t == RelationKind.OPPOSITE:
            loc.refs = [Mention(noun="it")]  # "in the opposite corner": of the part just named
        elif not loc.refs and t == "near" and self.at() in DIRS:
            loc.relation = None  # "nearest the top-left corner": the corner itself
        elif len(loc.refs) != (2 if t == "between" else 1):
            loc.relation = None
            self.unknown.append(REL_TEXT[t])

    def _aside(self) -> None:
        """``( ... )`` right after a part: its location, id or size ("the gear (top left)")."""
        depth, j = 0, self.i
        while j < len(self.t):
            depth += {"(": 1, ")": -1}.get(self.t[j], 0)
            if depth == 0:
                break
            j += 1
        inner = ClauseParser(self.t[self.i + 1:j]).parse()
        self.i = j + 1
        if set(inner.unknown_words) & set(REL_TEXT.values()):  # "(the one left of centre, 5)"
            return self.unknown.extend(inner.unknown_words)  # a relation not read: no place
        if len(inner.tokens) == 1 and inner.tokens[0].isdigit() and self.mentions:
            inner.locator.id = int(inner.tokens[0])  # "small gear (2) only": its overlay number
            inner.locator.words.append(f"part {inner.locator.id}")
            inner.numbers.clear()
        target = self.mentions[-1] if self.mentions else None
        if (self.last is not None and self.last is not target and not self.last.is_anaphor
                and self.last.noun is not None and not self.last.unknown):
            target = self.last  # "the one next to the big gear (#1)": the gear's id
        said_again = (target is not None and len(inner.mentions) == 1
                      and inner.mentions[0].size is None
                      and inner.mentions[0].noun in (target.noun, "*"))
        if said_again and not inner.locator.empty:
            inner.mentions = []  # "the small gear (it's the gear on the right)": its place
        if not inner.locator.empty and not inner.mentions:
            if (self.mentions and target is self.mentions[-1] and self.loc.id is None
                    and inner.locator.id is not None and len(inner.locator.selectors) == 1):
                self.loc = self.loc.refined_by(inner.locator)  # "the big gear on the left (#1)"
            elif target is not None:
                self.asides.append((target, inner.locator))
            else:
                self.loc = inner.locator
        elif target is not None and not inner.mentions and target.size is None:
            target.size = next((w for w in inner.tokens if w in _SIZE), None)
        elif inner.mentions:
            self.mentions.extend(inner.mentions)

    def _sort_phrase(self) -> bool:
        """A sort phrase at the cursor (:func:`~covillm.grounding.sorts.sort_phrase_at`)."""
        got = sort_phrase_at(self.t, self.i)
        if got is None:
            return False
        self.instr = True
        self.sort, n = got
        self.i += n
        return True

    def _ordinal(self) -> None:
        t = self.at()
        k = ORDINALS.get(t, -1)  # -1: "last"
        j = self.i + 1
        while j < len(self.t) and self.t[j] in ("one", "part", "piece", "object", *_NOUN):
            j += 1
        nxt = self.t[j] if j < len(self.t) else ""
        nxt2 = self.t[j + 1] if j + 1 < len(self.t) else ""
        nxt3 = self.t[j + 2] if j + 2 < len(self.t) else ""
        loc = self.loc
        if nxt == "from" and (nxt2 in DIRS or (nxt2 == "the" and nxt3 in DIRS)):
            side = nxt2 if nxt2 in DIRS else nxt3
            after = j + (2 if nxt2 in DIRS else 3)
            sweep = after < len(self.t) and self.t[after] in ("to", "towards")
            if side != "middle" and not sweep:  # "first from left to right" is a sort
                loc.ordinal = (k if k > 0 else 1, side if k > 0 else Side(side).opposite.value)
                loc.words.append(f"{t} from the {side}")
                self.i = j + (2 if nxt2 in DIRS else 3)
                return
        if nxt in ("row", "column"):
            loc.line = (nxt, k)
            loc.words.append(f"{t} {nxt}")
            self.i = j + 1
            return
        if nxt in ("biggest", "smallest"):
            loc.size = (nxt == "biggest", k if k > 0 else 99)
            loc.words.append(f"{t} {nxt}")
            self.i = j + 1
            return
        if nxt in DIRS - {"middle"} and nxt2 not in ("row", "column", "to", "towards"):
            loc.ordinal = (k, nxt) if k > 0 else (1, Side(nxt).opposite.value)
            loc.words.append(f"{t} from the {nxt}")
            self.i = j + 1
            return
        # an ordering word
        self.position = "first" if k == 1 else ("last" if k == -1 else k)
        self.ranks.append(k)
        self.instr = True
        self.i += 1

    def _direction(self) -> None:
        self.i += self.loc.add_direction(self.at(), self.at(1))
