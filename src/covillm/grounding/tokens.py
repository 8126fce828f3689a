"""Operator words → canonical tokens: the tokenizer and its phrase rewriting.

:func:`tokenize` lowers the text, maps catalog phrases, splits tokens, repairs typos and maps
synonyms with the word tables of :mod:`covillm.grounding.vocabulary`; the phrase pass then
rewrites multi-word phrases into the single tokens the clause parser reads: relations ("to the
right of" → ``rightof``, "above and to the left of" → ``aboveleft``, "diagonally opposite" →
``opposite``), depth words (front/back/near/far, see :mod:`covillm.grounding.language`), ordering
words ("followed by" → ``then``, "start with" → ``first``) and ids ("part 3" → ``id3``).
"""

from __future__ import annotations

import re

from covillm.grounding import clock
from covillm.grounding.depth import at_the_centre, depth_at
from covillm.grounding.disfluency import without_prowords
from covillm.grounding.heard import heard
from covillm.grounding.language import (
    DEPTH_SIDES,
    FAR_WORDS,
    NEAR_WORDS,
    OPERATOR_WORDS,
    PICTURE_MIDDLE,
    Side,
)
from covillm.grounding.shorthand import expand, orders
from covillm.grounding.vocabulary import (
    ARRANGEMENT,
    COMPARATIVES,
    DESTINATIONS,
    DIR_WORDS,
    ENDS_WITH,
    HYPHEN_WORDS,
    ID_PREFIXES,
    INTENSIFIERS,
    NOUN_WORDS,
    NUMBER_WORDS,
    OTHER_WAY,
    SHAPE_WORDS,
    SIZE_WORDS,
    SUPERLATIVES,
    TABLE_WORDS,
    TOKEN,
    VERBS,
    Comparative,
    PluralNoun,
    Vocabulary,
    phrase_re,
    plural,
)


def tokenize(text: str, vocab: Vocabulary) -> list[str]:
    """Canonical tokens of one message (see module docstring)."""
    s = text.lower()
    for a, b in (("\u2019", "'"), ("\u2013", "-"), ("\u2014", "-"), ("\u2192", "->")):
        s = s.replace(a, b)
    if vocab.phrase_synonyms:
        names = dict(vocab.phrase_synonyms)
        s = phrase_re(vocab.phrase_synonyms).sub(lambda m: f" {names[m.group(0)]} ", s)
    s = clock.rewrite(s)  # "at three o'clock" → "at clock3"
    s = OTHER_WAY.sub(" in reverse order ", s)  # before "round" becomes the shape word
    for pat, rep in HYPHEN_WORDS:
        s = re.sub(pat, rep, s)
    s = ARRANGEMENT.sub(" ", s)
    s = re.sub(r"(\d)\.(?!\d)", r"\1 .", s)
    s = re.sub(r"\b(no|nr|num)\.", r"\1", s)
    s = re.sub(r"\s-+\s", " , ", s)  # a spaced dash parts clauses: "medium gear - middle"
    s = s.replace("->", " \u21d2 ").replace("=>", " \u21d2 ").replace("-", " ")
    raw = heard(without_prowords([x for w in TOKEN.findall(s) for x in expand(w)]))
    words: list[str] = []
    for w in raw:
        if w == "\u21d2":
            words.append("->")
            continue
        if w.startswith("#"):
            words.append("id" + w[1:].strip())
            continue
        if w.endswith("'s"):
            words.extend([w[:-2], "is"])
            continue
        if w == "its" and (not words or words[-1] in (".", ",", ";", "?", "!", "and", "but")):
            words.extend(["it", "is"])  # "its the medium one": the apostrophe left out
            continue
        w = plural(w)
        many = isinstance(w, PluralNoun)
        w = plural(vocab.repair(w))
        words.append(PluralNoun(w) if many and not isinstance(w, PluralNoun) else w)
    out = at_the_centre(orders(_phrases(words, vocab)))
    shapes = set(SHAPE_WORDS.values())  # "the flat bar-shaped pin": one shape said twice
    return [t for i, t in enumerate(out) if not (i and t == out[i - 1] and t in shapes)]


_BY_WHAT = frozenset({"size", "height", "row", "column", "kind", "type", "shape", "area"})

PICTURE_WORDS = frozenset({"picture", "pic", "image", "photo", "frame", "screen", "overlay",
                           "view", "camera"})

ALONE = "alone"
"""The token of a part said to stand by itself (:class:`~covillm.grounding.language.Isolated`)."""

_ALONE_WORDS = frozenset({"alone", "lone", "isolated", "solitary", "standalone"})
_AWAY_WORDS = frozenset({"farthest", "furthest", "far", "farther", "further", "away", "apart",
                         "separate", "separated"})


def _isolation(w: list[str], i: int) -> int:
    """How many tokens at ``w[i]`` say that a part stands by itself (0: none): "by itself", "on
    its own", "all alone", "lone", "(the one) farthest / away / apart from the others (rest)"."""
    def at(k: int) -> str:
        return w[k] if 0 <= k < len(w) else ""

    if w[i] in _ALONE_WORDS:
        return 1
    if w[i] == "all" and at(i + 1) == "alone":
        return 2
    if w[i] in ("by", "near") and at(i + 1) == "itself":
        return 2
    if w[i] in ("on", "of") and at(i + 1) == "its" and at(i + 2) == "own":
        return 3
    if w[i] not in _AWAY_WORDS:
        return 0
    j = i + 1
    if at(j) == "away":
        j += 1
    if at(j) != "from":
        return 0
    j += 1
    if at(j) == "all":
        j += 1
    if at(j) != "the":
        return 0
    if at(j + 1) in ("others", "rest"):
        return j + 2 - i
    if at(j + 1) == "other" and at(j + 2) in ("part", "one", "piece"):
        return j + 3 - i
    return 0


def _phrases(w: list[str], vocab: Vocabulary) -> list[str]:
    out: list[str] = []
    i = 0
    n = len(w)

    def at(k: int) -> str:
        return w[k] if 0 <= k < n else ""

    while i < n:
        t = w[i]
        if (t in ("row", "column") and at(i + 1) in ("on", "at", "in") and at(i + 2) == "the"
                and at(i + 3) in (("left", "right") if t == "column" else ("top", "bottom"))):
            out.extend([at(i + 3), t])  # "the column on the left": the left column
            i += 4
            continue
        if (DIR_WORDS.get(t) == "middle" and at(i + 1) == "of" and at(i + 2) == "the"
                and at(i + 3) in PICTURE_WORDS | TABLE_WORDS):
            out.append(PICTURE_MIDDLE)  # "the centre of the picture": the image's middle
            i += 4
            continue
        if t == "that" and at(i + 1) in ("is", "'s") and at(i + 2) in ("all", "it") and at(
                i + 3) in ("", ".", ",", "!", ";"):
            i += 3  # "that's all", "that's it": the instruction ends, no part is meant
            continue
        if (t, at(i + 1), at(i + 2)) in (("at", "the", "end"), ("at", "the", "very")) and (
                at(i + 2) == "end" or at(i + 3) == "end"):
            out.append("last")  # "add the big gear at the end": its step is the last
            i += 3 if at(i + 2) == "end" else 4
            continue
        lone = _isolation(w, i)
        if lone:  # "by itself", "on its own", "farthest from the others": one token
            out.append(ALONE)
            i += lone
            continue
        # depth: the operator stands at the bottom edge (covillm.grounding.language)
        if (t in NEAR_WORDS | FAR_WORDS and at(i + 1) in ("one", "part", "piece", "thing")
                and at(i + 2) in ("to", "from") and at(i + 3) in OPERATOR_WORDS):
            out += [Side.BOTTOM.value if t in NEAR_WORDS else Side.TOP.value, at(i + 1)]
            i += 4  # "the closest one to me": the front one
            continue
        depth = depth_at(w, i)
        if depth is not None:
            out.append(depth[0])
            i += depth[1]
            continue
        # "right next to", "just above", "directly below": intensifiers of a relation
        if t in ("right", "just", "directly", "immediately", "straight") and (at(i + 1) in (
            "next", "above", "below", "under", "beneath", "underneath", "beside", "over", "by",
            "near", "adjacent", "behind",
        ) or (at(i + 1), at(i + 2)) == ("in", "front") or (
                t == "right" and at(i + 1) in ("in", "at") and at(i + 2) == "the"
                and (at(i + 3) in DIR_WORDS or at(i + 3) in DEPTH_SIDES))):
            # "right in the middle", "right at the back": an intensifier, not the right side
            i += 1
            continue
        # "install on the big gear": the step's own part goes onto the one named there
        if (t in VERBS and at(i + 1) in ("on", "onto") and at(i + 2) == "the"
                and (at(i + 3) in SIZE_WORDS or at(i + 3) in NOUN_WORDS)):
            out.extend([t, "it"])
            i += 3
            while at(i) in SIZE_WORDS or at(i) in SHAPE_WORDS or at(i) in NOUN_WORDS:
                i += 1
            continue
        # the board's destinations are not parts: "the big shaft", "its hole"
        if t in SIZE_WORDS and at(i + 1) in DESTINATIONS:
            i += 1
            continue
        # relations
        if t in ("to", "on") and at(i + 1) == "the" and at(i + 2) in ("right", "left") and (
            at(i + 3) == "of" or (at(i + 3) == "side" and at(i + 4) == "of")
        ):
            out.append(at(i + 2) + "of")
            i += 4 if at(i + 3) == "of" else 5
            continue
        if (t in ("on", "to", "at") and at(i + 1) == "its"
                and at(i + 2) in ("lower", "bottom", "upper", "top")
                and at(i + 3) in ("left", "right")):
            up = "above" if at(i + 2) in ("upper", "top") else "below"
            out.extend([up + at(i + 3), "it"])  # "to its lower right": below and right of it
            i += 4
            continue
        if at(i) == "its" and at(i + 1) in ("neighbour", "neighbor") and at(i + 2) == "on" and (
                at(i + 3) == "the" and at(i + 4) in ("left", "right")):
            out.extend([at(i + 4) + "of", "it"])  # "its neighbour on the left": left of it
            i += 5
            continue
        if t in ("on", "to") and at(i + 1) == "its" and at(i + 2) in ("right", "left"):
            out.extend([at(i + 2) + "of", "it"])  # "on its right": right of the part just named
            i += 4 if at(i + 3) == "side" else 3
            continue
        if t in ("right", "left") and at(i + 1) == "of":
            out.append(t + "of")
            i += 2
            continue
        # "everything except / apart from / other than / but the gear": what is left out
        if (t, at(i + 1)) in (("apart", "from"), ("other", "than"), ("except", "for"),
                              ("leave", "out")):
            out.append("except")  # "leave out #2": what is left out
            i += 2
            continue
        if t in ("excluding", "skip", "omit", "exclude", "without", "ignore", "disregard") or (
                t == "but" and at(i - 1) in ("all", "everything", "them")) or (
                t == "leave" and at(i + 1) in ("the", "both", "them", "those", "these", "all")):
            # "leave the other two": what is left out
            out.append("except")
            i += 1
            continue
        if t == "on" and at(i + 1) == "top" and at(i + 2) == "of":
            out.append("above")
            i += 3
            continue
        if (t == "opposite" or (t == "diagonally" and at(i + 1) == "opposite")
                or (t == "across" and at(i + 1) == "from")):
            out.append("opposite")  # "diagonally opposite the gear", "across from it"
            i += 2 if t != "opposite" else 1
            if at(i) in ("to", "of", "from"):
                i += 1
            continue
        if t == "over" and at(i + 1) in ("on", "at", "in", "there", "here", "to", "by"):
            i += 1  # "over on the right-hand side": where, not above
            continue
        if t in ("above", "over"):
            out.append("above")
            i += 1
            continue
        if t in ("below", "under", "beneath", "underneath"):
            out.append("below")
            i += 1
            continue
        if t in ("next", "close", "closest", "nearest", "near", "adjacent", "closer",  # "closer
                 "nearer") and at(i + 1) == "to":  # to it": the nearer one
            out.append("near")
            i += 2
            continue
        if t in ("beside", "besides", "alongside", "nearest", "closest", "near", "by") and not (
            t == "by" and out and out[-1] in ("followed", "then")
        ):
            after_part = bool(out) and out[-1] in ("one", "part", "pin", "gear", "is", "the")
            if t == "by" and ((bool(out) and not after_part) or at(i + 1) in _BY_WHAT):
                out.append(t)
                i += 1
                continue
            out.append("near")
            i += 1
            continue
        # ordering language
        if t == "followed" and at(i + 1) == "by":
            out.append("then")
            i += 2
            continue
        if t == "after" and at(i + 1) in ("that", "this", "which", "those", "these") and not (
                at(i + 1) in ("those", "these") and at(i + 2) in ("", ".", ",", "!", "?", ";")):
            out.append("then")  # ("X after those." is after all the others: read as said)
            i += 2
            continue
        if t in ("afterwards", "afterward", "subsequently", "thereafter") or (
                t == "after" and (at(i + 1) in ("", ",", ".", ";", ":") or at(i + 1) in VERBS)):
            # ("and after put the medium gear", "after, the big pin": afterwards)
            out.append("then")
            i += 1
            continue
        if t == "next" and at(i + 1) != "to":
            out.append("then")
            i += 1
            continue
        if t in ("finally", "lastly") or (t in ("at", "in") and at(i + 1) == "the"
                                           and at(i + 2) == "end"):
            out.append("finally")
            i += 1 if t in ("finally", "lastly") else 3
            continue
        if t in ("end", "ends", "edge", "side") and out and out[-1] in (
                "left", "right", "top", "bottom"):
            i += 1  # "the one on the right end": a place, not the verb "end"
            continue
        if t in ENDS_WITH and at(i + 1) == "with":  # "start with A", "finish with B": a verb
            out.extend(["start", "first"] if t[0] in "sb" else ["finish", "last"])  # stays, so
            i += 2  # a "counting from the left" scope does not read "first" as a rank
            continue
        if t in ("firstly", "initially"):
            out.append("first")
            i += 1
            continue
        # ids: "part 3", "number three", "#3"
        if t in ID_PREFIXES and (at(i + 1).isdigit() or at(i + 1) in NUMBER_WORDS):
            nxt = at(i + 1)
            out.append(f"id{nxt if nxt.isdigit() else NUMBER_WORDS[nxt]}")
            i += 2
            continue
        if t in ID_PREFIXES and at(i + 1) in ("no", "number", "#") and at(i + 2).isdigit():
            out.append(f"id{at(i + 2)}")
            i += 3
            continue
        # words
        if t in SUPERLATIVES:
            out.append(SUPERLATIVES[t])
        elif t == "middle" and _noun_follows(w, i + 1) and not _sized_after(w, i + 1):
            out.append("medium")
        elif t in DIR_WORDS:
            out.append(DIR_WORDS[t])
        elif t in SIZE_WORDS:
            out.append(Comparative(SIZE_WORDS[t]) if t in COMPARATIVES else SIZE_WORDS[t])
        elif t in SHAPE_WORDS:
            out.append(SHAPE_WORDS[t])
        elif t in NOUN_WORDS:
            noun = NOUN_WORDS[t]
            out.append(PluralNoun(noun) if isinstance(t, PluralNoun) else noun)
        elif t in INTENSIFIERS:
            pass
        else:
            out.append(t)
        i += 1
    return _diagonals(out)


_VERTICAL = {"above": "above", "below": "below"}
_HORIZONTAL = {"leftof": "left", "rightof": "right"}


def _diagonals(w: list[str]) -> list[str]:
    """ "above and to the left of it" → ``aboveleft it``: two relations of crossing axes joined by
    "and" (either order) are one diagonal relation."""
    out: list[str] = []
    i = 0
    while i < len(w):
        a, mid = w[i], w[i + 1] if i + 1 < len(w) else ""
        j = i + 2 if mid == "and" else i + 1
        b = w[j] if j < len(w) else ""
        if a in _VERTICAL and b in _HORIZONTAL:
            out.append(_VERTICAL[a] + _HORIZONTAL[b])
            i = j + 1
        elif a in _HORIZONTAL and b in _VERTICAL and mid == "and":
            out.append(_VERTICAL[b] + _HORIZONTAL[a])
            i = j + 1
            if i < len(w) and w[i] == "of":
                i += 1  # "left of and above it" reads "left and above of it" too
        else:
            out.append(a)
            i += 1
    return out


def _sized_after(w: list[str], k: int) -> bool:
    """ "The middle gear is the small gear": the clause gives the part a size of its own after
    a linker, so "middle" is its place, not its size."""
    for j in range(k, min(k + 4, len(w))):
        if w[j] in (".", ",", ";", "and", "then"):
            return False
        if w[j] in ("is", "are", "'s"):
            return any(x in SIZE_WORDS for x in w[j + 1:j + 4])
    return False


def _noun_follows(w: list[str], k: int) -> bool:
    """A part noun right after ``k`` (one shape word allowed): "middle gear", "middle round pin"."""
    for j in range(k, min(k + 2, len(w))):
        if w[j] in NOUN_WORDS:
            return True
        if w[j] not in SHAPE_WORDS:
            return False
    return False
