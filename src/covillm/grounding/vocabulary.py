"""The grounder's vocabulary: operator words → canonical tokens.

Normalization, in order:

1. lower case; catalog synonyms with digits ("20-tooth gear", "8x7 pin") become canonical names;
2. tokens (words, numbers, ``#n``, punctuation that separates clauses);
3. typo repair: an unknown word becomes the grammar word (same first letter, or the first two
   swapped) among those :mod:`rapidfuzz` finds similar (Indel ratio ≥ ``cutoff``) with the
   smallest optimal-string-alignment distance, when that is within one edit (two for words of
   eight letters or more, and only a swap for three-letter words; edits are insertions,
   deletions, substitutions and swaps of neighbours) and the choice is unique
   (ordinary English words and the names of parts the catalog does not hold are never "repaired"
   into grammar words);
4. synonyms: large→big, little/tiny→small, middle-sized→medium, round→circular,
   rectangle/square→rectangular, peg→pin, cog→gear, centre/center→middle, upper→top, leftmost→left…;
5. phrases: "to the right of"→``rightof``, "next to"/"beside"/"closest to"→``near``, "part 3" /
   "#3" / "number 3"→``id3``, "then"/"after that"/"followed by"→``then``,
   "middle gear"→"medium gear".

Components are ``[size] [shape] noun`` with the catalog's sizes, shapes and nouns.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass
from functools import lru_cache

from rapidfuzz import fuzz, process
from rapidfuzz.distance import OSA

from covillm.catalog import Catalog
from covillm.grounding.language import (
    DEPTH_RELATIONS,
    DEPTH_SIDES,
    FAR_WORDS,
    NEAR_WORDS,
    OPERATOR_WORDS,
    Side,
)

SIZE_WORDS = {
    "small": "small", "little": "small", "tiny": "small", "mini": "small", "smaller": "small",
    "medium": "medium", "mid": "medium", "midsize": "medium", "midsized": "medium",
    "intermediate": "medium", "moderate": "medium",
    "big": "big", "large": "big", "bigger": "big", "larger": "big",
}
SHAPE_WORDS = {
    "circular": "circular", "round": "circular", "cylindrical": "circular", "circle": "circular",
    "cylinder": "circular", "rounded": "circular",
    "rectangular": "rectangular", "rectangle": "rectangular", "square": "rectangular",
    "rect": "rectangular", "squared": "rectangular", "flat": "rectangular",
}
NOUN_WORDS = {"gear": "gear", "cog": "gear", "gearwheel": "gear", "pin": "pin", "peg": "pin",
              "dowel": "pin"}
UNKNOWN_PART_WORDS = {
    "bolt", "screw", "nut", "washer", "spring", "bearing", "bracket", "rod", "belt", "pulley",
    "block", "cube", "ball", "sphere", "cable", "connector", "clip", "hinge", "spacer", "bushing",
    "rivet", "housing", "motor", "sensor", "wrench", "sprocket", "nail", "magnet", "disc", "disk",
    "cap", "key", "stud", "wheel", "gasket", "ring", "tube", "pipe",
}
DESTINATIONS = {"shaft", "shafts", "axle", "hole", "holes", "slot", "slots", "post", "spot",
                "board", "plate", "socket"}
UNKNOWN_SHAPE_WORDS = {"hex", "hexagonal", "triangular", "triangle", "oval", "star", "octagonal",
                       "conical", "threaded", "hexagon", "pentagonal", "l-shaped", "spur"}
UNKNOWN_SIZE_WORDS = {"huge", "giant", "enormous", "xl", "massive", "extra", "miniature"}
DIR_WORDS = {
    "left": "left", "leftmost": "left", "lefthand": "left",
    "right": "right", "rightmost": "right", "righthand": "right",
    "top": "top", "upper": "top", "topmost": "top", "uppermost": "top", "highest": "top",
    "bottom": "bottom", "lower": "bottom", "bottommost": "bottom", "lowermost": "bottom",
    "lowest": "bottom",
    "middle": "middle", "centre": "middle", "center": "middle", "central": "middle",
    "centermost": "middle", "centremost": "middle",
}
SUPERLATIVES = {"biggest": "biggest", "largest": "biggest", "smallest": "smallest",
                "tiniest": "smallest"}
ORDINALS = {
    "first": 1, "1st": 1, "second": 2, "2nd": 2, "third": 3, "3rd": 3, "fourth": 4, "4th": 4,
    "fifth": 5, "5th": 5, "sixth": 6, "6th": 6, "seventh": 7, "7th": 7, "eighth": 8, "8th": 8,
    "ninth": 9, "9th": 9,
}
NUMBER_WORDS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7,
                "eight": 8, "nine": 9, "ten": 10}
ID_PREFIXES = {"part", "number", "no", "nr", "num", "id", "detection", "object", "item", "label",
               "labelled", "labeled", "marked", "tagged", "tag", "blob", "piece", "box", "index",
               "obj", "det"}
VERBS = {
    "assemble", "install", "insert", "place", "put", "mount", "build", "pick", "grab", "take",
    "do", "start", "begin", "fit", "attach", "move", "handle", "stack", "load", "seat", "plug",
    "assembly", "sequence", "proceed", "continue", "finish", "end", "go", "add", "use", "want",
    "need", "like", "please", "followed",
}
INTENSIFIERS = {"far", "very", "extreme", "furthest", "farthest", "most", "outermost", "utmost"}
LINKERS = {"is", "are", "=", ":", "->", "sits", "lies", "located", "positioned", "s", "being",
           "corresponds", "represents", "means", "was", "'s"}
COMMON = {
    "the", "a", "an", "it", "its", "one", "ones", "and", "or", "but", "with", "that", "this",
    "these", "those", "them", "they", "then", "there", "here", "where", "which", "what", "who",
    "can", "could", "you", "we", "i", "me", "my", "be", "been", "should", "would", "will", "let",
    "make", "get", "sure", "okay", "ok", "yes", "not", "on", "in", "at", "of", "to", "from",
    "for", "by", "as", "so", "just", "also", "now", "same", "said", "order", "sitting", "lying",
    "see", "thing", "things", "side", "edge", "bit", "way", "least", "rest", "other", "others",
    "another", "both", "each", "every", "all", "everything", "pieces", "items", "image",
    "picture", "photo", "table", "board", "workspace", "screen", "overlay", "frame", "corner",
    "after", "before", "next", "finally", "lastly", "last", "row", "column", "columns", "rows",
    "between", "above", "below", "under", "beneath", "underneath", "beside", "near", "nearest",
    "closest", "close", "adjacent", "over", "named", "listed", "gave", "given", "described",
    "mentioned", "told", "say", "when", "into", "onto", "hole", "slot", "shaft", "done",
    "parts", "part", "objects", "object", "components", "component", "tooth", "teeth", "mm",
    "first", "second", "third", "fourth", "their", "is", "are", "was", "were",
    "two", "three", "four", "five", "lot", "up", "down", "has", "have", "had", "does", "did",
    "if", "than", "only", "sorry", "mean", "meant", "actually", "correction", "instead", "wrong",
    "think", "right", "left", "top", "bottom", "middle", "center", "centre", "your", "our",
    "hand", "position", "place", "spot", "area", "again", "any", "some", "how", "about",
    "neighbour", "neighbor", "alongside", "towards", "toward", "away", "farther", "further",
    "far", "very", "most", "leftmost", "rightmost", "going", "goes", "come", "comes", "afterwards",
    "afterward", "subsequently", "initially", "end", "finish", "start", "begin", "seen", "viewed",
    "looking", "look", "camera", "view", "robot", "arm", "assembled", "installed",
}


COLOURS = {"red", "blue", "green", "black", "white", "grey", "gray", "yellow", "silver", "brown",
           "orange", "pink", "purple", "dark", "light", "shiny", "metal", "steel", "plastic"}


@dataclass(frozen=True)
class Vocabulary:
    """Canonical token sets derived from a catalog, plus the grammar's own words."""

    sizes: frozenset[str]
    shapes: frozenset[str]
    nouns: frozenset[str]
    phrase_synonyms: tuple[tuple[str, str], ...]
    grammar: tuple[str, ...]
    cutoff: float = 0.75

    @classmethod
    def from_catalog(cls, catalog: Catalog) -> Vocabulary:
        sizes = frozenset(p.size for p in catalog.parts)
        shapes = frozenset(p.category.split()[0] for p in catalog.parts if " " in p.category)
        nouns = frozenset(p.category.split()[-1] for p in catalog.parts)
        phrases = sorted(
            ((s.lower(), p.name) for p in catalog.parts for s in p.synonyms
             if re.search(r"\d", s)),
            key=lambda x: -len(x[0]),
        )
        grammar = sorted(
            set(SIZE_WORDS) | set(SHAPE_WORDS) | set(NOUN_WORDS) | set(DIR_WORDS)
            | set(SUPERLATIVES) | {w for w in ORDINALS if w.isalpha()} | VERBS | ID_PREFIXES
            | {"between", "above", "below", "under", "beneath", "underneath", "beside", "nearest",
               "closest", "adjacent", "then", "finally", "lastly", "after", "before", "next",
               "row", "column", "order", "everything", "corner", "from", "the", "one",
               "remaining", "other", "last", "behind", "front"}
            | set(DEPTH_SIDES) | FAR_WORDS | NEAR_WORDS | UNKNOWN_PART_WORDS
        )
        return cls(sizes, shapes, nouns, tuple(phrases), tuple(w for w in grammar if len(w) >= 3))

    def component_name(self, size: str, shape: str | None, noun: str) -> str:
        """Canonical catalog name for a full description (``shape`` ignored for gears)."""
        if noun == "gear":
            return f"{size} gear"
        return f"{size} {shape} {noun}"

    def repair(self, word: str) -> str:
        """The closest grammar word for a misspelt ``word`` (or ``word`` itself); cached."""
        return _repair(self, word)

    def _repair(self, word: str) -> str:
        if len(word) < 3 or not word.isalpha() or word in COMMON or word in self.grammar:
            return word
        if word in UNKNOWN_SHAPE_WORDS or word in UNKNOWN_SIZE_WORDS:
            return word
        if word.endswith("s") and (word[:-1] in self.grammar or word[:-1] in COMMON):
            return word
        if word in COLOURS:
            return word
        limit = 1 if len(word) <= 7 else 2
        # typos keep the first letter (or swap the first two): that prunes the pool cheaply
        near = [g for g in self.grammar if abs(len(g) - len(word)) <= limit
                and (g[0] == word[0] or g[:2] == word[1::-1])]
        if len(word) == 3:
            # three letters: only a swap ("pni"); one changed letter is often a real word
            # ("too" is not "top")
            pool = [g for g in near if sorted(g) == sorted(word)]
        else:
            pool = [g for g, _, _ in process.extract(word, near, scorer=fuzz.ratio, limit=6,
                                                     score_cutoff=100 * self.cutoff)]
        scored = sorted((osa_distance(word, g), -fuzz.ratio(word, g), g) for g in pool)
        if not scored or scored[0][0] > limit:
            return word
        best = scored[0][2]
        if word.startswith(best) and word[len(best):] in ("d", "ed", "ing", "s", "es", "er", "ly"):
            return word  # an inflection ("stacked"), not a typo of "stack"
        if len(scored) > 1 and scored[1][:2] == scored[0][:2]:
            return word  # two equally close grammar words: leave it
        return scored[0][2]


@lru_cache(maxsize=4096)
def _repair(vocab: Vocabulary, word: str) -> str:
    return vocab._repair(word)


def osa_distance(a: str, b: str) -> int:
    """Optimal-string-alignment edit distance (insert, delete, substitute, swap neighbours)."""
    return int(OSA.distance(a, b))


_TOKEN = re.compile(
    r"#\s*\d+|\d+(?:st|nd|rd|th)\b|\d+(?:\.\d+)?|[a-z]+(?:'[a-z]+)?|\u21d2|[.,;:!?=()/|\n]"
)
_HYPHEN_WORDS = (
    (r"\b(?:middle|mid|medium)[- ]sized?\b", "medium"),
    (r"\bsmall[- ]sized?\b", "small"),
    (r"\b(?:big|large)[- ]sized?\b", "big"),
    (r"\bleft[- ]most\b", "leftmost"), (r"\bright[- ]most\b", "rightmost"),
    (r"\btop[- ]most\b", "topmost"), (r"\bbottom[- ]most\b", "bottommost"),
    (r"\bleft[- ]hand\b", "lefthand"), (r"\bright[- ]hand\b", "righthand"),
    (r"\bup[- ]?top\b", "top"),
)


_ARRANGEMENT = re.compile(
    r"\b(?:one (?:behind|above|below|under|beneath|over|after|in front of|next to|beside) "
    r"(?:the )?(?:other|another)|(?:next to|beside|behind) each other|side by side"
    r"|in a (?:row|line|column)|in a line)\b")
"""How the parts stand as a whole ("three parts stand one behind the other"): no part's place."""


@lru_cache(maxsize=8)
def _phrase_re(phrases: tuple[tuple[str, str], ...]) -> re.Pattern[str]:
    alternatives = "|".join(re.escape(p) for p, _ in phrases)  # longest first
    return re.compile(rf"(?<![\w-])(?:{alternatives})(?![\w-])")


def _plural(word: str) -> str:
    if word in ("gears", "cogs", "pins", "pegs", "dowels", "ones", "parts", "pieces", "objects",
                "items", "rows", "columns", "bolts", "screws", "nuts", "washers", "springs"):
        return word[:-1]
    return word


def plain(text: str) -> str:
    """``text`` as quotes are compared: lower case, single spaces, no end punctuation."""
    return " ".join(text.lower().split()).strip(" .,;:")


def tokenize(text: str, vocab: Vocabulary) -> list[str]:
    """Canonical tokens of one message (see module docstring)."""
    s = text.lower()
    for a, b in (("\u2019", "'"), ("\u2013", "-"), ("\u2014", "-"), ("\u2192", "->")):
        s = s.replace(a, b)
    if vocab.phrase_synonyms:
        names = dict(vocab.phrase_synonyms)
        s = _phrase_re(vocab.phrase_synonyms).sub(lambda m: f" {names[m.group(0)]} ", s)
    for pat, rep in _HYPHEN_WORDS:
        s = re.sub(pat, rep, s)
    s = _ARRANGEMENT.sub(" ", s)
    s = re.sub(r"(\d)\.(?!\d)", r"\1 .", s)
    s = re.sub(r"\b(no|nr|num)\.", r"\1", s)
    s = re.sub(r"\s-+\s", " , ", s)  # a spaced dash parts clauses: "medium gear - middle"
    s = s.replace("->", " \u21d2 ").replace("=>", " \u21d2 ").replace("-", " ")
    raw = _TOKEN.findall(s)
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
        w = _plural(w)
        w = vocab.repair(w)
        w = _plural(w)
        words.append(w)
    return _phrases(words, vocab)


def _phrases(w: list[str], vocab: Vocabulary) -> list[str]:
    out: list[str] = []
    i = 0
    n = len(w)

    def at(k: int) -> str:
        return w[k] if 0 <= k < n else ""

    while i < n:
        t = w[i]
        # depth: the operator stands at the bottom edge (covillm.grounding.language)
        depth = _depth(w, i)
        if depth is not None:
            out.append(depth[0])
            i += depth[1]
            continue
        # "right next to", "just above", "directly below": intensifiers of a relation
        if t in ("right", "just", "directly", "immediately", "straight") and at(i + 1) in (
            "next", "above", "below", "under", "beneath", "underneath", "beside", "over", "by",
            "near", "adjacent",
        ):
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
        if t in ("on", "to") and at(i + 1) == "its" and at(i + 2) in ("right", "left"):
            out.extend([at(i + 2) + "of", "it"])  # "on its right": right of the part just named
            i += 4 if at(i + 3) == "side" else 3
            continue
        if t in ("right", "left") and at(i + 1) == "of":
            out.append(t + "of")
            i += 2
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
        if t in ("above", "over"):
            out.append("above")
            i += 1
            continue
        if t in ("below", "under", "beneath", "underneath"):
            out.append("below")
            i += 1
            continue
        if t in ("next", "close", "closest", "nearest", "near", "adjacent") and at(i + 1) == "to":
            out.append("near")
            i += 2
            continue
        if t in ("beside", "besides", "alongside", "nearest", "closest", "near", "by") and not (
            t == "by" and out and out[-1] in ("followed", "then")
        ):
            if t == "by" and out and out[-1] not in ("one", "part", "pin", "gear", "is", "the"):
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
        if t == "after" and at(i + 1) in ("that", "this", "which", "those", "these"):
            out.append("then")
            i += 2
            continue
        if t in ("afterwards", "afterward", "subsequently", "thereafter"):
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
        if t in ("start", "starting", "begin", "beginning") and at(i + 1) == "with":
            out.append("first")  # "start with the one below": that one first
            i += 2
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
        elif t == "middle" and _noun_follows(w, i + 1):
            out.append("medium")
        elif t in DIR_WORDS:
            out.append(DIR_WORDS[t])
        elif t in SIZE_WORDS:
            out.append(SIZE_WORDS[t])
        elif t in SHAPE_WORDS:
            out.append(SHAPE_WORDS[t])
        elif t in NOUN_WORDS:
            out.append(NOUN_WORDS[t])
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


def _depth(w: list[str], i: int) -> tuple[str, int] | None:
    """A depth phrase at ``w[i]`` as ``(canonical token, words read)``, else ``None``:
    "in front of" → ``below``, "behind" → ``above``, "front"/"back"/"rear" → a side, "far"
    (not before a side: "far left" stays left) and "closest to me" / "the near side" → a side."""
    t = w[i]
    nxt = w[i + 1] if i + 1 < len(w) else ""
    after = w[i + 2] if i + 2 < len(w) else ""
    if t == "in" and nxt == "front" and after == "of":
        return DEPTH_RELATIONS["in front of"], 3
    if t == "behind":
        return DEPTH_RELATIONS["behind"], 1
    if t in DEPTH_SIDES:
        return DEPTH_SIDES[t].value, 1
    if t in FAR_WORDS:
        j = i + 1
        while j < len(w) and w[j] in ("to", "the", "on", "towards", "toward", "at", "over"):
            j += 1
        if j < len(w) and (w[j] in DIR_WORDS or w[j] == "corner"):
            if j == i + 1 and w[j] in ("left", "right") and _says_near_side(w):
                return Side.TOP.value, 1  # "far left" against "near left": the back left
            return None  # "furthest to the right": an intensifier of the side
        if nxt == "from":
            if after in OPERATOR_WORDS:
                return Side.TOP.value, 3
            if after == "the" and i + 3 < len(w) and w[i + 3] in OPERATOR_WORDS:
                return Side.TOP.value, 4
            return None
        return Side.TOP.value, 2 if nxt in ("away", "end", "side", "edge") else 1
    if t in NEAR_WORDS:
        if nxt in OPERATOR_WORDS:
            return Side.BOTTOM.value, 2
        if nxt == "to" and after in OPERATOR_WORDS:
            return Side.BOTTOM.value, 3
        if nxt == "to" and after == "the" and i + 3 < len(w) and w[i + 3] in OPERATOR_WORDS:
            return Side.BOTTOM.value, 4
        if t == "near" and nxt in ("side", "end", "edge"):
            return Side.BOTTOM.value, 2
        if nxt in _NEAR_FOLLOWERS and after != "to":
            return Side.BOTTOM.value, 1  # "the near one", "near left", "Near: ...", "the close one"
    return None


_NEAR_FOLLOWERS = frozenset({"one", "part", "piece", "left", "right", "row", ":", ",", ".", "",
                             "corner", "lefthand", "righthand", "leftmost", "rightmost"})


def _says_near_side(w: list[str]) -> bool:
    """Whether the words use "near" for the operator's side next to a side ("near left")."""
    return any(a in NEAR_WORDS and b in ("left", "right") for a, b in itertools.pairwise(w))


def _noun_follows(w: list[str], k: int) -> bool:
    """A part noun right after ``k`` (one shape word allowed): "middle gear", "middle round pin"."""
    for j in range(k, min(k + 2, len(w))):
        if w[j] in NOUN_WORDS:
            return True
        if w[j] not in SHAPE_WORDS:
            return False
    return False


@lru_cache(maxsize=8)
def vocabulary_for(catalog: Catalog) -> Vocabulary:
    return Vocabulary.from_catalog(catalog)
