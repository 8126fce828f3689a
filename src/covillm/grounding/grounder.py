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

import itertools
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from covillm.catalog import Catalog
from covillm.grounding import spatial
from covillm.grounding.cues import Cues, Grounding, GroundingError, Issue
from covillm.grounding.vocabulary import (
    LINKERS,
    ORDINALS,
    UNKNOWN_PART_WORDS,
    UNKNOWN_SHAPE_WORDS,
    UNKNOWN_SIZE_WORDS,
    VERBS,
    Vocabulary,
    tokenize,
    vocabulary_for,
)
from covillm.perception.detections import DetectionsFile

_SEP = {".", ";", "!", "?", "\n", ",", "/", "|", "and", "then", "finally", "&"}
_SENTENCE = {".", ";", "!", "?", "\n"}
_DIRS = {"left", "right", "top", "bottom", "middle"}
_RELS = {"rightof", "leftof", "above", "below", "near", "between"}
_SIZE = {"small", "medium", "big"}
_SHAPE = {"circular", "rectangular"}
_NOUN = {"gear", "pin"}
_ARTICLES = {"the", "a", "an", "that", "this", "one", "part", "piece", "object", "item"}
_GENERIC = {"one", "other", "rest", "remaining", "another"}
_REL_TEXT = {"rightof": "right of", "leftof": "left of", "above": "above", "below": "below",
             "near": "next to", "between": "between"}


@dataclass
class Mention:
    """A part as named: canonical words, or the unknown words it used.

    ``noun`` is ``"*"`` for "the big one" (any part of that size) and ``"it"`` / ``"it2"`` /
    ``"them"`` for pronouns resolved against the parts named just before.
    """

    size: str | None = None
    shape: str | None = None
    noun: str | None = None
    unknown: str | None = None

    @property
    def text(self) -> str:
        if self.unknown:
            return self.unknown
        noun = "one" if self.noun == "*" else self.noun
        return " ".join(w for w in (self.size, self.shape, noun) if w)

    @property
    def is_anaphor(self) -> bool:
        return self.noun in ("it", "it2")


@dataclass
class Locator:
    """Every spatial constraint of one clause (see :mod:`covillm.grounding.spatial`)."""

    words: list[str] = field(default_factory=list)
    id: int | None = None
    h: str | None = None
    v: str | None = None
    ordinal: tuple[int, str] | None = None
    line: tuple[str, str | int] | None = None
    relation: str | None = None
    refs: list[Mention | int] = field(default_factory=list)
    size: tuple[bool, int] | None = None

    @property
    def empty(self) -> bool:
        return (self.id is None and self.h is None and self.v is None and self.ordinal is None
                and self.line is None and self.relation is None and self.size is None)

    @property
    def text(self) -> str:
        return ", ".join(_words(self))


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


@dataclass
class Fact:
    """A classification fact: ``mention`` lies where ``locator`` says (message index ``msg``)."""

    mention: Mention
    locator: Locator
    msg: int
    component: str | None = None
    ids: list[int] | None = None
    pending: str | None = None


def _split(tokens: list[str]) -> list[tuple[list[str], str]]:
    """Clauses with the separator that opened them ("." for the first one)."""
    out: list[tuple[list[str], str]] = []
    cur: list[str] = []
    opener = "."
    in_between = False
    depth = 0
    for t in tokens:
        depth += {"(": 1, ")": -1}.get(t, 0)
        if t == "between":
            in_between = True
        if t == "and" and in_between:
            cur.append("&")
            in_between = False
            continue
        if t.startswith("list") and t[4:].isdigit():
            if cur:
                out.append((cur, opener))
            cur = [t]
            opener = "\n"  # a numbered item starts a sentence of its own
            continue
        if t in _SEP and depth <= 0:
            if cur:
                out.append((cur, opener))
            cur = []
            opener = t
            if t in _SENTENCE:
                in_between = False
            if t in ("then", "finally"):
                cur.append(t)
            continue
        cur.append(t)
    if cur:
        out.append((cur, opener))
    return out


def _list_markers(tokens: list[str]) -> list[str]:
    """``1.`` / ``1)`` / ``step 1:`` at a line start or after a listed part become ``listN``."""
    out: list[str] = []
    i = 0
    expect = -1  # the next list number once a list has started
    while i < len(tokens):
        t = tokens[i]
        start = not out or out[-1] in (".", "\n", ";", ",", ":")
        if t == "step" and i + 1 < len(tokens) and tokens[i + 1].isdigit():
            out.append(f"list{tokens[i + 1]}")
            i += 3 if i + 2 < len(tokens) and tokens[i + 2] in (":", ".", ")", ",") else 2
            continue
        nxt = tokens[i + 1] if i + 1 < len(tokens) else ""
        after = tokens[i + 2] if i + 2 < len(tokens) else ""
        line_start = not out or out[-1] in ("\n", ":", ".")
        if (t.isdigit() and nxt in (".", ")") and after and not after.isdigit()
                and after not in LINKERS
                and ((int(t) == 1 and (line_start or nxt == ")")) or int(t) == expect)
                and (start or out[-1] in _NOUN or out[-1] == "\n")):
            out.append(f"list{t}")
            expect = int(t) + 1
            i += 2
            continue
        out.append(t)
        i += 1
    return out


class _ClauseParser:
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

    def at(self, k: int = 0) -> str:
        j = self.i + k
        return self.t[j] if 0 <= j < len(self.t) else ""

    def mention(self) -> Mention | None:
        """``[size] [shape] noun`` (or unknown words + noun) starting at the cursor."""
        j = self.i
        m = Mention()
        unknown: list[str] = []
        while j < len(self.t):
            w = self.t[j]
            if w in _SIZE and m.size is None and m.shape is None:
                m.size = w
            elif w in _SHAPE and m.shape is None:
                m.shape = w
            elif w in UNKNOWN_SHAPE_WORDS or w in UNKNOWN_SIZE_WORDS:
                unknown.append(w)
            elif w in _NOUN:
                m.noun = w
                j += 1
                break
            elif w in ("one", "part", "piece") and m.size and not unknown:
                m.noun = "*"  # "the big one": any part of that size
                j += 1
                break
            elif w in UNKNOWN_PART_WORDS:
                unknown.append(w)
                m.unknown = " ".join([*(x for x in (m.size, m.shape) if x), *unknown])
                j += 1
                break
            else:
                break
            j += 1
        if m.noun is None and m.unknown is None:
            return None
        if unknown and m.unknown is None:
            m.unknown = " ".join([*unknown, *(x for x in (m.size, m.shape, m.noun) if x)])
        self.i = j
        return m

    def ref(self) -> Mention | int | None:
        while self.at() in _ARTICLES or self.at() == "of":
            if self.at() == "one" and self.at(1) not in _SIZE | _SHAPE | _NOUN:
                break
            self.i += 1
        t = self.at()
        if t.startswith("id") and t[2:].isdigit():
            self.i += 1
            return int(t[2:])
        if t in ("them", "those", "these", "both"):
            self.i += 1
            return Mention(noun="them")
        if t in ("it", "that", "this"):
            self.i += 1
            return Mention(noun="it")
        return self.mention()

    def parse(self) -> Clause:
        loc = self.loc
        negated = self.at() in ("not", "rather", "instead")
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
            elif t in _RELS:
                self._relation(t)
            elif t in ORDINALS or t == "last":
                self._ordinal()
            elif t in _DIRS | {"biggest", "smallest"} and self._sort_phrase():
                pass
            elif t in ("biggest", "smallest"):
                loc.size = (t == "biggest", 1)
                loc.words.append(t)
                self.i += 1
            elif t in _DIRS:
                self._direction()
            elif t.isdigit() and (self.at(1) in LINKERS or self.at(-1) in LINKERS
                                  or self.at(-1) in ("=", ":", "->") or (
                                      self.i == 0 and self.at(1) in ("the", "a", "an"))):
                loc.id = int(t)
                loc.words.append(f"part {loc.id}")
                self.i += 1
            elif t.isdigit():
                self.numbers.append(int(t))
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
            elif t in ("before", "after"):
                # "X after Y": Y first; "after X, Y" keeps the text order; "before X, Y": Y first
                if self.mentions:
                    self.after_swap = t == "after"
                elif t == "before":
                    self.before_next = True
                self.instr = True
                self.i += 1
            elif t == "finally":
                self.position = "last"
                self.instr = True
                self.i += 1
            elif t == "then" or t in VERBS or t in ("order", "all", "everything"):
                self.instr = True
                self.i += 1
            elif t in LINKERS:
                self.linker = True
                self.i += 1
            else:
                self.i += 1
        return Clause(self.t, self.mentions, self.loc, self.instr, self.linker, self.position,
                      self.after_swap, self.before_next, self.list_marker, self.unknown,
                      self.asides, self.numbers, self.last, negated)

    def _relation(self, t: str) -> None:
        loc = self.loc
        self.i += 1
        loc.relation = t
        loc.words.append(_REL_TEXT[t])
        refs = [self.ref()]
        if t == "between" and isinstance(refs[0], Mention) and refs[0].noun == "them":
            refs = [Mention(noun="it2"), Mention(noun="it")]
        elif t == "between":
            if self.at() in ("&", "and"):
                self.i += 1
            refs.append(self.ref())
        loc.refs = [r for r in refs if r is not None]
        self.last = next((r for r in reversed(loc.refs) if isinstance(r, Mention)), self.last)
        if not loc.refs and t in ("above", "below"):
            loc.relation = None  # "the pin below": at the bottom
            loc.v = "top" if t == "above" else "bottom"
        elif not loc.refs and t == "near" and self.at() in _DIRS:
            loc.relation = None  # "nearest the top-left corner": the corner itself
        elif len(loc.refs) != (2 if t == "between" else 1):
            loc.relation = None
            self.unknown.append(_REL_TEXT[t])

    def _aside(self) -> None:
        """``( ... )`` right after a part: its location, id or size ("the gear (top left)")."""
        depth, j = 0, self.i
        while j < len(self.t):
            depth += {"(": 1, ")": -1}.get(self.t[j], 0)
            if depth == 0:
                break
            j += 1
        inner = _ClauseParser(self.t[self.i + 1:j]).parse()
        self.i = j + 1
        target = self.mentions[-1] if self.mentions else None
        if not inner.locator.empty and not inner.mentions:
            if target is not None:
                self.asides.append((target, inner.locator))
            else:
                self.loc = inner.locator
        elif target is not None and not inner.mentions and target.size is None:
            target.size = next((w for w in inner.tokens if w in _SIZE), None)
        elif inner.mentions:
            self.mentions.extend(inner.mentions)

    def _sort_phrase(self) -> bool:
        """ "(from) left to right", "biggest to smallest", "bottom up": an ordering, not a place."""
        if self.at() in ("top", "bottom") and self.at(1) in ("up", "upwards", "down", "downwards"):
            self.instr = True
            self.i += 2
            return True
        j = 1
        if self.at(j) in ("one", "part"):
            j += 1
        if self.at(j) not in ("to", "->", "towards", "through"):
            return False
        j += 1
        if self.at(j) == "the":
            j += 1
        if self.at(j) not in _DIRS | {"biggest", "smallest"}:
            return False
        self.instr = True
        self.i += j + 1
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
        if nxt == "from" and (nxt2 in _DIRS or (nxt2 == "the" and nxt3 in _DIRS)):
            side = nxt2 if nxt2 in _DIRS else nxt3
            if side != "middle":
                loc.ordinal = (k if k > 0 else 1, side if k > 0 else _OPPOSITE[side])
                loc.words.append(f"{t} from the {side}")
                self.i = j + (2 if nxt2 in _DIRS else 3)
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
        if nxt in ("left", "right", "top", "bottom") and nxt2 not in ("row", "column"):
            loc.ordinal = (k, nxt) if k > 0 else (1, _OPPOSITE[nxt])
            loc.words.append(f"{t} from the {nxt}")
            self.i = j + 1
            return
        # an ordering word
        self.position = "first" if k == 1 else ("last" if k == -1 else k)
        self.instr = True
        self.i += 1

    def _direction(self) -> None:
        t = self.at()
        loc = self.loc
        if self.at(1) in ("row", "column"):
            loc.line = (self.at(1), t)
            loc.words.append(f"{t} {self.at(1)}")
            self.i += 2
            return
        loc.words.append(t)
        if t in ("left", "right"):
            loc.h = t
        elif t in ("top", "bottom"):
            loc.v = t
        elif loc.h is None and self.at(1) in ("left", "right"):
            loc.v = "middle"
        elif loc.v is None and self.at(1) in ("top", "bottom"):
            loc.h = "middle"
        elif loc.h is not None and loc.v is None:
            loc.v = "middle"
        elif loc.v is not None and loc.h is None:
            loc.h = "middle"
        else:
            loc.h = loc.h or "middle"
            loc.v = loc.v or "middle"
        self.i += 1


_OPPOSITE = {"left": "right", "right": "left", "top": "bottom", "bottom": "top"}
_ORDER_ALL = re.compile(r"\b(all|everything|every|each)\b")
_ORDER_NAMED = re.compile(r"\b(them|those|these|both)\b")
_IN_ORDER = re.compile(
    r"\b(in (that|this|the same|the given|the|the above|the listed|the following) order"
    r"|in order|in the order (i|you|they|it|as|given|listed|named|mentioned|described|said)"
    r"|same order|order (given|listed|named|described|mentioned|above))\b"
)
_ANY_ORDER = re.compile(r"\b(any|whatever|whichever|no particular) order\b")
_SORT = re.compile(
    r"\b(?:from )?(the )?(left|right|top|bottom|biggest|smallest|big|small)( one| part)?"
    r"( to| towards| through| ->) (the )?(left|right|top|bottom|biggest|smallest|big|small)\b"
)
_SORT_UPDOWN = re.compile(r"\b(?:from )?(?:the )?(bottom|top) (up|upwards|down|downwards)\b")


def _find_sort(text: str) -> tuple[str, str] | None:
    """The side an ordering starts from and its words: "from left to right" → ("left", ...)."""
    m = _SORT.search(text)
    if m is not None:
        return m.group(2), m.group(0)
    m2 = _SORT_UPDOWN.search(text)
    if m2 is not None:
        return m2.group(1), m2.group(0)
    return None


Resolver = Callable[[Mention], tuple[str | None, Issue | None]]


class Grounder:
    """Parses operator messages against one catalog (reuse it: the vocabulary is built once)."""

    def __init__(self, catalog: Catalog, tol_px: float = spatial.TOL_PX,
                 margin_px: float = spatial.MARGIN_PX) -> None:
        self.catalog = catalog
        self.vocab: Vocabulary = vocabulary_for(catalog)
        self.tol = tol_px
        self.margin = margin_px
        self._names = set(catalog.names())
        self._attrs = {
            p.name: (p.category.split()[-1],
                     p.category.split()[0] if " " in p.category else None, p.size)
            for p in catalog.parts
        }

    # ---------------------------------------------------------------- parsing
    def clauses(self, message: str) -> list[tuple[Clause, str]]:
        tokens = _list_markers(tokenize(message, self.vocab))
        return [(_ClauseParser(c).parse(), opener) for c, opener in _split(tokens)]

    def _canonical(self, m: Mention) -> str | None:
        if m.unknown or m.noun is None or m.size is None:
            return None
        if m.noun == "pin" and m.shape is None:
            return None
        name = self.vocab.component_name(m.size, m.shape, m.noun)
        return name if name in self._names else None

    def _fits(self, m: Mention, name: str) -> bool:
        noun, shape, size = self._attrs[name]
        return (m.noun in (noun, "*") and (m.size is None or m.size == size)
                and (m.shape is None or noun == "gear" or m.shape == shape))

    # ---------------------------------------------------------------- main
    def ground(self, detections: DetectionsFile, messages: Sequence[str]) -> Grounding:
        if isinstance(messages, str):
            messages = [messages]
        messages = [m for m in messages if m and m.strip()]
        if not messages:
            raise GroundingError("no operator message given")
        points = spatial.points_of(detections)
        by_id = {p.id: p for p in points}
        issues: list[Issue] = []
        parsed = [self.clauses(m) for m in messages]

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
                    "unknown_part",
                    f"I do not know a part called '{m.unknown}'. The parts I know are: "
                    f"{', '.join(self.catalog.names())}. Which one did you mean?")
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
                    "ambiguous_reference",
                    f"'the {m.text}' could be the {' or the '.join(fits)}. Which one do you mean?")
            options = [p.name for p in self.catalog.parts if self._fits(m, p.name)]
            return None, Issue(
                "incomplete_name", f"Which {m.text} do you mean: the {' or the '.join(options)}?")

        facts: list[Fact] = []
        bare: list[tuple[int, Locator]] = []
        instr_msgs: list[tuple[int, list[tuple[Clause, Mention | Locator]]]] = []
        unparsed: list[str] = []
        unparsed_names: set[str] = set()  # parts named in words the parser did not understand
        for k, clauses in enumerate(parsed):
            self._read_message(k, clauses, points, resolve, facts, bare, instr_msgs, issues,
                               unparsed, unparsed_names)

        # components of facts
        for f in facts:
            if f.component is None:
                f.component, iss = resolve(f.mention)
                if iss:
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
        if instr_msgs:
            k, items = instr_msgs[-1]
            text = " ".join(" ".join(c.tokens) for c, _ in parsed[k])
            seq = self._order(items)
            ordered = len(seq) >= 2 and not _ANY_ORDER.search(text)
            sort = _find_sort(text)
            quantified = bool(_ORDER_ALL.search(text) or _ORDER_NAMED.search(text))
            if not seq and (_ORDER_ALL.search(text) or sort):
                all_parts = True
                ordered = bool(_IN_ORDER.search(text) or sort) and not _ANY_ORDER.search(text)
            elif not seq and (_IN_ORDER.search(text) or _ORDER_NAMED.search(text)):
                named_in_order = True  # "assemble them in that order": what was named, as named
                ordered = bool(_IN_ORDER.search(text)) and not _ANY_ORDER.search(text)

        # bare answers ("part 4") bind to the first instructed part not yet placed
        names_in_items: list[str] = []
        for _, it in seq:
            if isinstance(it, Mention):
                item_name, _ = resolve(it)
                if item_name and item_name not in names_in_items:
                    names_in_items.append(item_name)
        bound = False
        for k, locator in bare:
            if k == 0:
                unparsed.append(locator.text)
                continue
            placed = self._merge(facts, None)
            failing = {f.component for f in facts if f.pending and f.component}
            order = names_in_items or full
            target = next((n for n in order if n not in placed or n in failing), None)
            if target is None:
                unparsed.append(locator.text)
                continue
            fact = Fact(Mention(), locator, k, component=target)
            facts.append(fact)
            ids, problem = self._locate(fact, points, by_id, placed, resolve)
            fact.ids = ids
            bound = True
            if ids is None or len(ids) != 1:
                fact.pending = (problem.message if problem else
                                f"'{locator.text}' does not single out one part. "
                                f"Which part is the {target}?")
        if bound:  # relations may hang on a part the answer placed
            for f in facts:
                if f.pending and not (f.ids and len(f.ids) == 1) and f.mention.noun is not None:
                    f.pending, f.ids = None, None
            self._locate_all(facts, points, by_id, resolve)

        merge_issues: list[Issue] = []
        assign = self._merge(facts, merge_issues)
        issues.extend(merge_issues)
        superseded = self._superseded(facts)
        for idx, f in enumerate(facts):
            if f.pending and idx not in superseded:
                code = ("no_match" if "points at no part" in f.pending
                        or f.pending.startswith("There is no part")
                        else "contradiction" if f.pending.startswith("You said the")
                        else "ambiguous_location" if "equally" in f.pending
                        or "single out" in f.pending else "unresolved_reference")
                issues.append(Issue(code, f.pending))

        instructed: list[str] = []
        repeated: list[str] = []
        for _, it in seq:
            if isinstance(it, Mention):
                item_name, iss = resolve(it)
                if iss:
                    issues.append(iss)
                elif item_name and item_name not in instructed:
                    instructed.append(item_name)
                elif item_name:
                    repeated.append(item_name)
            else:
                ids, _problem = self._locate(Fact(Mention(), it, 0, component="?"), points,
                                             by_id, assign, resolve)
                det = ids[0] if ids and len(ids) == 1 else None
                name = next((c for c, d in assign.items() if d == det), None)
                if name is None:
                    issues.append(Issue(
                        "unnamed_location",
                        f"Which part is '{it.text}'? Tell me what it is "
                        f"(for example 'part {det or 1} is the small gear')."))
                elif name not in instructed:
                    instructed.append(name)
                else:
                    repeated.append(name)
        if repeated:
            issues.append(Issue(
                "repeated_in_order",
                f"You named the {' and the '.join(dict.fromkeys(repeated))} more than once in the "
                "order. In which order should I assemble the parts?", blocking=False))
        if all_parts or named_in_order:
            instructed = sorted(assign, key=lambda c: self._mention_rank(c, facts))
        elif quantified and seq:
            # "assemble both, gear first": the items only order some of the named parts
            named = sorted(assign, key=lambda c: self._mention_rank(c, facts))
            rest = [n for n in named if n not in instructed]
            if rest:
                lasts = [n for (c, it), n in zip(seq, instructed, strict=False)
                         if c.position == "last"]
                head = [n for n in instructed if n not in lasts]
                instructed = head + rest + lasts
                ordered = ordered and len(rest) <= 1
        if all_parts:
            if sort:
                instructed = self._sorted(instructed, assign, by_id, sort, issues)
            unnamed = [d.id for d in detections.detections if d.id not in assign.values()]
            if unnamed:
                issues.append(Issue(
                    "unnamed_part",
                    f"You asked for every part, but I do not know what {_parts(unnamed)} "
                    f"{'are' if len(unnamed) > 1 else 'is'}. Please name "
                    f"{'them' if len(unnamed) > 1 else 'it'}."))

        # parts placed but left out of ``assign`` were contradicted: that question is asked already
        contradicted = {f.component for f in facts
                        if f.component and f.ids and len(f.ids) == 1 and f.component not in assign}
        for want in instructed:
            if want not in assign and want not in contradicted and not any(
                f.component == want and f.pending for f in facts
            ):
                issues.append(Issue(
                    "unnamed_instructed",
                    f"You asked me to assemble the {want}, but did not say where it is. "
                    f"Which part is the {want}?", blocking=want not in unparsed_names))
        if not seq and not instructed and not all_parts and not named_in_order:
            named_text = ", ".join(f"the {n}" for n in assign) or "no part"
            issues.append(Issue(
                "no_instruction",
                f"What should I assemble, and in which order? So far you named {named_text}."))
        for u in unparsed:
            issues.append(Issue(
                "unparsed", f"I did not understand '{u}'. Could you say it another way "
                "(for example 'the leftmost part is the small gear')?", blocking=False))
        if len(instructed) > len(detections.detections):
            issues.append(Issue(
                "too_many",
                f"You asked for {len(instructed)} parts but I see only "
                f"{len(detections.detections)}. Which ones should I assemble?"))

        issues = _dedupe(issues)
        cues = Cues(assignments=dict(assign), instructed=tuple(instructed), ordered=ordered,
                    all_parts=all_parts, issues=tuple(issues))
        if issues:
            first = sorted(issues, key=lambda i: (not i.blocking, _PRIORITY.get(i.code, 50)))
            question = " ".join(i.message for i in first[:2])
            return Grounding(cues=cues, question=question, code=first[0].code)
        return Grounding(cues=cues, steps=tuple((n, assign[n]) for n in instructed))

    # ---------------------------------------------------------------- one message
    def _read_message(self, k: int, clauses: list[tuple[Clause, str]],
                      points: list[spatial.Point], resolve: Resolver, facts: list[Fact],
                      bare: list[tuple[int, Locator]],
                      instr_msgs: list[tuple[int, list[tuple[Clause, Mention | Locator]]]],
                      issues: list[Issue], unparsed: list[str], unparsed_names: set[str]) -> None:
        """Facts, bare answers and instruction items of message ``k``."""
        items: list[tuple[Clause, Mention | Locator]] = []
        prev_instr = False
        pending_first: Clause | None = None
        last_mention: Mention | None = None
        scope: Locator | None = None
        seen: list[Mention] = []
        listing_facts, listing_issues, listed = self._listing(clauses, points, k)
        facts.extend(listing_facts)
        issues.extend(listing_issues)
        for (c, _), (nxt, nopener) in itertools.pairwise(clauses):
            # "gear then pin": a bare name right before a "then" clause is instructed too
            if (nopener == "then" and c.mentions and c.locator.empty and not c.linker
                    and nxt.instr):
                c.instr = True
        for c, opener in clauses:
            if id(c) in listed or c.negated:
                continue  # "..., not part 1": the correction itself says where it is
            if opener in _SENTENCE:
                scope = None
            for m in c.mentions:
                if m.unknown:
                    _, iss = resolve(m)
                    if iss:
                        issues.append(iss)
            for w in c.unknown_words:
                rel = w in _REL_TEXT.values()
                issues.append(Issue(
                    "unparsed" if rel else "unknown_part",
                    f"I do not understand '{w}' here. The parts I know are: "
                    f"{', '.join(self.catalog.names())}.", blocking=not rel))
            refs_now: list[Mention | int] = []
            for r in c.locator.refs:
                if isinstance(r, Mention) and r.is_anaphor:
                    back = 1 if r.noun == "it" else 2
                    r = seen[-back] if len(seen) >= back else r
                refs_now.append(r)
            c.locator.refs = refs_now
            # "the pin at the top right is the small circular one": one part, two names
            if (len(c.mentions) == 2 and c.linker and "before" not in c.tokens
                    and "after" not in c.tokens and not any(m.unknown for m in c.mentions)):
                merged = _merge_mentions(*c.mentions)
                if merged is not None:
                    c.mentions = [merged]
            # "the gear is top left, it's the medium one": more words for the part just named
            if (c.tokens[0] in ("it", "that", "this") and c.linker and c.locator.empty
                    and len(c.mentions) == 1 and last_mention is not None):
                merged = _merge_mentions(last_mention, c.mentions[0])
                if merged is not None:
                    last_mention.size, last_mention.shape, last_mention.noun = (
                        merged.size, merged.shape, merged.noun)
                    continue
            instr = c.instr or (
                prev_instr and not c.linker and opener in (",", "and", "&", "then", "/"))
            located = not c.locator.empty
            targets = [m for m in c.mentions if not m.unknown]
            only_line = (located and c.locator.line is not None and c.locator.h is None
                         and c.locator.v is None and c.locator.ordinal is None
                         and c.locator.id is None and c.locator.relation is None)
            if only_line and not c.mentions and not instr:
                scope = c.locator  # "In the top row, the left one is ..."
                prev_instr = instr
                continue
            if only_line and c.asides:
                scope = c.locator  # "Top row: medium gear (left), big pin (right)."
                located = False
            if scope is not None:
                for loc in [c.locator, *(a for _, a in c.asides)]:
                    if not loc.empty and loc.line is None:
                        loc.line = scope.line
            for m, loc in c.asides:
                facts.append(Fact(m, loc, k))
            if located and len(targets) == 1:
                facts.append(Fact(targets[0], c.locator, k))
            elif located and len(targets) > 1:
                unparsed.append(" ".join(c.tokens))
                unparsed_names.update(n for n in map(self._canonical, c.mentions) if n)
            elif (located and not c.mentions and c.tokens[0] in ("which", "that", "who")
                  and last_mention is not None):
                facts.append(Fact(last_mention, c.locator, k))  # "..., which is at the left"
            elif located and not c.mentions and not instr:
                bare.append((k, c.locator))
            elif targets and not located and not instr and not c.asides:
                # a name with neither a place nor an instruction: never drop it silently
                unparsed.append(" ".join(c.tokens))
                unparsed_names.update(n for n in map(self._canonical, c.mentions) if n)
            if instr:
                n_items = len(items)
                if (c.position is not None and not targets and not c.numbers
                        and not (located and not c.mentions)):
                    pending_first = c
                if targets:
                    for m in targets:
                        items.append((c, m))
                elif located and not c.mentions:
                    items.append((c, c.locator))
                elif c.numbers and not c.mentions:
                    for n in c.numbers:  # "assemble 3, 1, 4"
                        items.append((c, Locator(words=[f"part {n}"], id=n)))
                if len(items) == n_items and any(t in _GENERIC for t in c.tokens):
                    unparsed.append(" ".join(c.tokens))  # "... and the other one"
                if pending_first is not None and pending_first is not c and items:
                    # "First, the gear": the marker applies to the next item
                    last = items[-1][0]
                    if last.position is None:
                        last.position = pending_first.position
                    pending_first = None
            if c.last is not None:
                last_mention = c.last
            for said in [*c.locator.refs, *c.mentions]:
                if isinstance(said, Mention) and not said.unknown and not said.is_anaphor:
                    name = self._canonical(said) or said.text
                    seen[:] = [x for x in seen if (self._canonical(x) or x.text) != name]
                    seen.append(said)
            prev_instr = instr
        whole = " ".join(" ".join(c.tokens) for c, _ in clauses)
        if items or ((_ORDER_ALL.search(whole) or _IN_ORDER.search(whole)
                     or _ORDER_NAMED.search(whole)) and any(c.instr for c, _ in clauses)):
            instr_msgs.append((k, items))
        for c, _ in clauses:
            if not c.mentions and c.locator.empty and c.instr is False and not c.negated and any(
                t in _DIRS | _RELS for t in c.tokens
            ):
                unparsed.append(" ".join(c.tokens))

    # ---------------------------------------------------------------- helpers
    def _locate_all(self, facts: list[Fact], points: list[spatial.Point],
                    by_id: dict[int, spatial.Point], resolve: Resolver) -> None:
        fact_issue: dict[int, Issue] = {}
        for _ in range(len(facts) + 1):
            changed = False
            assign = self._merge(facts, issues_out=None)
            for idx, f in enumerate(facts):
                if f.component is None or (f.ids is not None and len(f.ids) == 1):
                    continue
                ids, problem = self._locate(f, points, by_id, assign, resolve)
                if ids is None:
                    if problem:
                        fact_issue[idx] = problem
                    continue
                if problem:
                    fact_issue[idx] = problem
                else:
                    fact_issue.pop(idx, None)
                if ids != f.ids:
                    f.ids = ids
                    changed = True
            if not changed:
                break
        for idx, f in enumerate(facts):
            if f.component is None:
                continue
            if f.ids is None or (not f.ids and idx in fact_issue):
                iss = fact_issue.get(idx)
                if iss:
                    f.pending = iss.message
                continue
            if not f.ids:
                f.pending = (f"'{f.locator.text}' points at no part. "
                             f"Which part is the {f.component}?")
            elif len(f.ids) > 1:
                f.pending = (f"'{f.locator.text}' fits parts {_join(f.ids)} equally. "
                             f"Which one is the {f.component}?")

    def _listing(self, clauses: list[tuple[Clause, str]], points: list[spatial.Point], k: int
                 ) -> tuple[list[Fact], list[Issue], set[int]]:
        """ "From left to right: A, B, C" (no verb): the parts in that spatial order."""
        facts: list[Fact] = []
        issues: list[Issue] = []
        used: set[int] = set()
        sentences: list[list[Clause]] = []
        for c, opener in clauses:
            if opener in _SENTENCE or not sentences:
                sentences.append([])
            sentences[-1].append(c)
        for sent in sentences:
            text = " ".join(" ".join(c.tokens) for c in sent)
            m = _find_sort(text)
            if m is None or m[0] not in ("left", "right", "top", "bottom") or any(
                c.instr and any(t in VERBS for t in c.tokens) for c in sent
            ):
                continue
            names = [mm for c in sent for mm in c.mentions]
            numbers = [x for c in sent for x in
                       ([c.locator.id] if c.locator.id is not None else []) + c.numbers]
            side = m[0]
            key: Callable[[spatial.Point], float] = {
                "left": lambda p: p.u, "right": lambda p: -p.u, "top": lambda p: p.v,
                "bottom": lambda p: -p.v}[side]
            if not names and len(numbers) == len(points):
                # "from left to right: 2, 4, 1, 3" restates the ids: check it
                used.update(id(c) for c in sent)
                truth = [p.id for p in sorted(points, key=key)]
                if numbers != truth:
                    issues.append(Issue(
                        "contradiction",
                        f"You listed the parts {m[1]} as {_join(numbers)}, but I see them "
                        f"as {_join(truth)}. Which is right?"))
                continue
            if len(names) < 2:
                continue
            used.update(id(c) for c in sent)
            if len(names) != len(points):
                issues.append(Issue(
                    "listing_count",
                    f"You listed {len(names)} parts '{m[1]}', but I see {len(points)}. "
                    "Which part is which?"))
                continue
            order = sorted(points, key=key)
            gaps = [abs(key(b) - key(a)) for a, b in itertools.pairwise(order)]
            if any(g <= self.tol for g in gaps):
                issues.append(Issue(
                    "ambiguous_location",
                    f"Some parts are level, so '{m[1]}' does not tell them apart. "
                    "Which part is which?"))
                continue
            for rank, (mm, p) in enumerate(zip(names, order, strict=True), start=1):
                words = [f"{spatial.ordinal(rank)} {m[1]}"]
                facts.append(Fact(mm, Locator(words=words, id=p.id), k))
        return facts, issues, used

    def _mention_rank(self, name: str, facts: list[Fact]) -> tuple[int, int]:
        for i, f in enumerate(facts):
            if f.component == name:
                return (f.msg, i)
        return (999, 0)

    def _sorted(self, names: list[str], assign: dict[str, int], by_id: dict[int, spatial.Point],
                m: tuple[str, str], issues: list[Issue]) -> list[str]:
        start = m[0]
        key: dict[str, float]
        if start in ("left", "right", "top", "bottom"):
            axis = "u" if start in ("left", "right") else "v"
            sign = 1.0 if start in ("left", "top") else -1.0
            key = {n: sign * getattr(by_id[assign[n]], axis) for n in names}
            vals = sorted(key.values())
            if any(b - a <= self.tol for a, b in itertools.pairwise(vals)):
                issues.append(Issue(
                    "ambiguous_order",
                    f"Two parts are level, so '{m[1]}' does not fix the order. "
                    "In which order should I assemble them?"))
        else:
            sign = -1.0 if start in ("biggest", "big") else 1.0
            key = {}
            for n in names:
                w, h = self.catalog.get(n).footprint
                key[n] = sign * w * h
        return sorted(names, key=lambda n: key[n])

    def _order(self, items: list[tuple[Clause, Mention | Locator]]
               ) -> list[tuple[Clause, Mention | Locator]]:
        """Text order, then "first"/"last"/ordinals/numbered lists, then before/after pairs."""
        seq = list(items)
        for i in range(len(seq) - 1):
            c = seq[i][0]
            if c.after_swap and seq[i + 1][0] is c:
                seq[i], seq[i + 1] = seq[i + 1], seq[i]
            if c.before_next and seq[i + 1][0] is not c:
                seq[i], seq[i + 1] = seq[i + 1], seq[i]
        listed = [x for x in seq if x[0].list_marker is not None]
        if listed and len(listed) == len(seq):
            seq = sorted(seq, key=lambda x: x[0].list_marker or 0)
        explicit = {i: x[0].position for i, x in enumerate(seq) if isinstance(x[0].position, int)}
        firsts = [x for x in seq if x[0].position == "first"]
        lasts = [x for x in seq if x[0].position == "last"]
        middle = [x for x in seq if x[0].position is None]
        out = firsts + middle + lasts
        if explicit:
            slots: list[tuple[Clause, Mention | Locator] | None] = [None] * len(seq)
            rest = list(out)
            for i, pos in explicit.items():
                j = int(pos) - 1
                if 0 <= j < len(slots) and slots[j] is None:
                    slots[j] = seq[i]
                else:
                    rest.append(seq[i])
            it = iter(rest)
            out = [s if s is not None else next(it) for s in slots]
        return out

    def _superseded(self, facts: list[Fact]) -> set[int]:
        """Facts replaced by a later message about the same part or the same detection."""
        gone: set[int] = set()
        for i, f in enumerate(facts):
            for g in facts[i + 1:]:
                if g.msg <= f.msg:
                    continue
                same_part = g.component is not None and g.component == f.component
                same_det = (g.ids is not None and len(g.ids) == 1 and f.ids is not None
                            and len(f.ids) == 1 and g.ids == f.ids)
                if same_part or same_det:
                    gone.add(i)
        return gone

    def _merge(self, facts: list[Fact], issues_out: list[Issue] | None) -> dict[str, int]:
        """component → detection from resolved facts; later messages override earlier ones.

        Within what remains, a part placed on two detections or a detection given two parts is a
        contradiction: both stay unassigned (and ``issues_out`` gets the question).
        """
        gone = self._superseded(facts)
        assign: dict[str, int] = {}
        owner: dict[int, str] = {}
        bad_parts: set[str] = set()
        bad_dets: set[int] = set()
        for i, f in enumerate(facts):
            if i in gone or f.component is None or f.ids is None or len(f.ids) != 1:
                continue
            d = f.ids[0]
            if f.component in assign and assign[f.component] != d:
                bad_parts.add(f.component)
                if issues_out is not None:
                    issues_out.append(Issue(
                        "contradiction",
                        f"You placed the {f.component} on both part {assign[f.component]} and "
                        f"part {d}. Which one is it?"))
                continue
            if d in owner and owner[d] != f.component:
                bad_dets.add(d)
                if issues_out is not None:
                    issues_out.append(Issue(
                        "contradiction",
                        f"Part {d} was named both the {owner[d]} and the {f.component}. "
                        f"Which is it?"))
                continue
            assign[f.component] = d
            owner[d] = f.component
        return {c: d for c, d in assign.items() if c not in bad_parts and d not in bad_dets}

    def _locate(self, f: Fact, points: list[spatial.Point], by_id: dict[int, spatial.Point],
                assign: dict[str, int], resolve: Resolver
                ) -> tuple[list[int] | None, Issue | None]:
        """Ids the locator selects, or ``None`` while a reference part is not yet placed."""
        loc = f.locator
        other: list[int] | None = None
        by_id_ids: list[int] | None = None
        if loc.id is not None:
            if loc.id not in by_id:
                return [], Issue("no_match", f"There is no part {loc.id}; the parts are "
                                 f"{_join(sorted(by_id))}. Which part is the {f.component}?")
            by_id_ids = [loc.id]
        cands = list(points)
        constrained = False
        if loc.line is not None:
            axis, sel = loc.line
            groups = spatial.lines(cands, "row" if axis == "row" else "column")
            group: list[spatial.Point] | None
            if isinstance(sel, int):
                idx = sel - 1 if sel > 0 else len(groups) - 1
                group = groups[idx] if 0 <= idx < len(groups) else None
            elif sel in ("top", "left"):
                group = groups[0]
            elif sel in ("bottom", "right"):
                group = groups[-1]
            else:
                group = groups[len(groups) // 2] if len(groups) % 2 == 1 else None
            if group is None:
                return [], None
            cands = group
            constrained = True
        if loc.relation is not None:
            refs: list[spatial.Point] = []
            for r in loc.refs:
                if isinstance(r, int):
                    if r not in by_id:
                        return [], Issue("no_match", f"There is no part {r}.")
                    refs.append(by_id[r])
                    continue
                name, iss = resolve(r)
                if iss:
                    return None, iss
                if name is None:
                    return None, None
                if name == f.component:
                    return None, Issue("unresolved_reference",
                                       f"You placed the {name} relative to itself. Where is it?")
                if name not in assign:
                    return None, Issue(
                        "unresolved_reference",
                        f"You described the {f.component} as {loc.text}, but did not say where "
                        f"the {name} is. Which part is the {name}?")
                refs.append(by_id[assign[name]])
            if loc.relation == "between":
                ids = spatial.between(cands, refs[0], refs[1], self.margin)
            elif loc.relation == "near":
                ids = spatial.nearest(cands, refs[0], self.margin)
            else:
                direction = loc.relation.removesuffix("of")
                if loc.h or loc.v or loc.ordinal:
                    keep = _halfplane(cands, refs[0], direction, self.tol)
                    cands = [p for p in cands if p.id in keep]
                    constrained = True
                    ids = []
                else:
                    ids = spatial.relation(cands, refs[0], direction, self.tol, self.margin)
            if not (loc.h or loc.v or loc.ordinal):
                other = ids
        if other is None and (loc.ordinal or loc.h or loc.v or loc.size):
            if loc.ordinal:
                k, side = loc.ordinal
                other = spatial.ranked(cands, side, k, self.tol)
            elif loc.h and loc.v and not (loc.h == "middle" and loc.v == "middle"):
                other = spatial.anchored(cands, loc.h, loc.v, self.margin)
            elif loc.h == "middle" or loc.v == "middle":
                other = spatial.anchored(cands, None, None, self.margin)
            elif loc.h:
                other = spatial.extreme(cands, loc.h, self.tol)
            elif loc.v:
                other = spatial.extreme(cands, loc.v, self.tol)
            elif loc.size:
                largest, k = loc.size
                other = spatial.by_size(cands, largest, min(k, len(cands)))
        elif other is None and constrained:
            other = [p.id for p in cands]
        if by_id_ids is not None:
            if other is not None and other != by_id_ids and len(other) == 1:
                return [], Issue(
                    "contradiction",
                    f"You said the {f.component} is part {loc.id}, but '{loc.text}' is part "
                    f"{other[0]}. Which part is the {f.component}?")
            return by_id_ids, None
        if other is None:
            return [], None
        return other, None


def _halfplane(points: list[spatial.Point], ref: spatial.Point, direction: str,
               tol: float) -> set[int]:
    du, dv = {"right": (1, 0), "left": (-1, 0), "above": (0, -1), "below": (0, 1)}[direction]
    return {p.id for p in points
            if p.id != ref.id and (p.u - ref.u) * du + (p.v - ref.v) * dv > tol}


_PRIORITY = {"unknown_part": 0, "contradiction": 1, "ambiguous_reference": 2,
             "incomplete_name": 3, "no_match": 4, "ambiguous_location": 5,
             "unresolved_reference": 6, "unnamed_location": 7, "unnamed_instructed": 8,
             "unnamed_part": 9, "ambiguous_order": 10, "too_many": 11, "no_instruction": 12}


def _merge_mentions(a: Mention, b: Mention) -> Mention | None:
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


def _words(loc: Locator) -> list[str]:
    """The locator as a phrase for questions: "the leftmost part", "right of the small gear"."""
    out: list[str] = []
    if loc.id is not None:
        out.append(f"part {loc.id}")
    if loc.line is not None:
        axis, sel = loc.line
        out.append(f"the {spatial.ordinal(sel) if isinstance(sel, int) else sel} {axis}")
    if loc.ordinal is not None:
        k, side = loc.ordinal
        out.append(f"{spatial.ordinal(k)} from the {side}")
    if loc.h and loc.v:
        out.append("the middle" if loc.h == loc.v == "middle" else f"the {loc.v} {loc.h}")
    elif loc.h or loc.v:
        d = loc.h or loc.v or "middle"
        out.append({"left": "the leftmost part", "right": "the rightmost part",
                    "top": "the topmost part", "bottom": "the lowest part",
                    "middle": "the middle"}[d])
    if loc.relation is not None:
        refs = [f"part {r}" if isinstance(r, int) else f"the {r.text}" for r in loc.refs]
        out.append(f"{_REL_TEXT[loc.relation]} {' and '.join(refs)}")
    if loc.size is not None:
        largest, k = loc.size
        nth = "" if k == 1 else f"{spatial.ordinal(k)} "
        out.append(nth + ("biggest" if largest else "smallest"))
    return out or loc.words


def _parts(ids: Sequence[int]) -> str:
    return ("parts " if len(ids) > 1 else "part ") + _join(ids)


def _join(ids: Sequence[int]) -> str:
    ids = list(ids)
    if len(ids) == 1:
        return str(ids[0])
    return ", ".join(str(i) for i in ids[:-1]) + f" and {ids[-1]}"


def _dedupe(issues: list[Issue]) -> list[Issue]:
    seen: set[str] = set()
    out = []
    for i in issues:
        if i.message not in seen:
            seen.add(i.message)
            out.append(i)
    return out


_GROUNDERS: dict[int, tuple[Catalog, Grounder]] = {}


def ground(detections: DetectionsFile, messages: Sequence[str], catalog: Catalog) -> Grounding:
    """Ground the operator's ``messages`` (oldest first) on ``detections``."""
    held = _GROUNDERS.get(id(catalog))
    if held is None or held[0] is not catalog:
        held = (catalog, Grounder(catalog))
        _GROUNDERS[id(catalog)] = held
    return held[1].ground(detections, messages)
