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
5. phrases (:mod:`covillm.grounding.tokens`): "to the right of"→``rightof``, "next to"/"beside"/
   "closest to"→``near``, "part 3" / "#3" / "number 3"→``id3``, "then"/"after that"/
   "followed by"→``then``, "middle gear"→"medium gear".

Components are ``[size] [shape] noun`` with the catalog's sizes, shapes and nouns.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache

from rapidfuzz import fuzz, process
from rapidfuzz.distance import OSA

from covillm.catalog import Catalog
from covillm.grounding import clock
from covillm.grounding.language import (
    DEPTH_SIDES,
    FAR_WORDS,
    NEAR_WORDS,
)

SIZE_WORDS = {
    "small": "small", "little": "small", "tiny": "small", "mini": "small", "smaller": "small",
    "littler": "small", "tinier": "small",
    "medium": "medium", "mid": "medium", "midsize": "medium", "midsized": "medium",
    "intermediate": "medium", "moderate": "medium",
    "big": "big", "large": "big", "bigger": "big", "larger": "big",
    "greater": "big",
    # shorthand typed at the cell: "sm circ pin", "med gear", "lg rect pin"
    "sm": "small", "sml": "small", "med": "medium", "lg": "big", "lrg": "big",
    # how a part looks: "the fat one", "the skinny one"
    "fat": "big", "chunky": "big", "thick": "big", "skinny": "small", "thin": "small",
    "slim": "small",
}
SHAPE_WORDS = {
    "circular": "circular", "round": "circular", "cylindrical": "circular", "circle": "circular",
    "cylinder": "circular", "rounded": "circular",
    "rectangular": "rectangular", "rectangle": "rectangular", "square": "rectangular",
    "rect": "rectangular", "squared": "rectangular", "flat": "rectangular", "bar": "rectangular",
    "oblong": "rectangular", "boxy": "rectangular",
    "circ": "circular", "rnd": "circular",
}
NOUN_WORDS = {"gear": "gear", "cog": "gear", "gearwheel": "gear", "pin": "pin", "peg": "pin",
              "dowel": "pin",
              # how a newcomer sees them: "the big toothed wheel", "the flat bar-shaped pin"
              "wheel": "gear", "cogwheel": "gear", "sprocket": "gear"}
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
    # shorthand: "gear on L", "btm row", "lft to rt"
    "l": "left", "lft": "left", "r": "right", "rt": "right", "rgt": "right", "btm": "bottom",
    "bot": "bottom", "bttm": "bottom", "ctr": "middle", "cntr": "middle",
    # a map's compass on the picture: north is the top edge
    "north": "top", "northern": "top", "south": "bottom", "southern": "bottom",
    "west": "left", "western": "left", "east": "right", "eastern": "right",
    "northernmost": "top", "southernmost": "bottom", "westernmost": "left", "easternmost": "right",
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
OTHER_WAY = re.compile(r"\b(?:the )?other way (?:a)?round\b")
"""An order reversed, said as an idiom ("no, the other way round"): rewritten to "in reverse
order" before "round" becomes the shape word."""
ENDS_WITH = frozenset({"start", "starting", "begin", "beginning", "finish", "finishing", "end",
                       "ending"})
"""Verbs that, before "with", put a part first or last ("start with A", "finish with B")."""
TABLE_WORDS = frozenset({"table", "workspace", "bench", "desk", "surface"})
"""The camera looks down on the table: "the middle of the table" is the picture's middle."""
GROUP_COUNTS = {**{w: n for w, n in NUMBER_WORDS.items() if n >= 2}, "pair": 2, "both": 2}
"""How many parts a group is said to hold: "the two on the left", "the pair", "both"."""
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
LINKERS = {"is", "are", "=", ":", "->", "sits", "lies", "sit", "lie", "run", "runs", "form",
           "forms", "located", "positioned", "s", "being",
           "corresponds", "represents", "means", "was", "'s"}
COMMON = {*clock.TOKENS,
    "the", "a", "an", "it", "its", "one", "ones", "and", "or", "but", "with", "that", "this",
    "form", "forms", "formed", "forming",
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
    "line", "lined", "diagonal", "diagonally", "across", "stacked", "whole", "entire", "sized",
    "along", "apart", "except", "excluding", "besides",
    "mind", "kind", "standing", "stand", "wait", "hold", "uh", "um", "uhm", "erm", "hmm", "oops",
    "yeah", "yep", "alright",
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
        """The closest grammar word for a misspelt ``word`` (or ``word`` itself); cached.

        The cache is keyed by the plain string and a word it leaves alone is handed back as
        given: a :class:`PluralNoun` equals its singular, so a cache keyed by the token itself
        would hand an earlier "pins"' plural back for every later "pin", in any later request."""
        got = _repair(self, str(word))
        return word if got == word else got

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


TOKEN = re.compile(
    r"#\s*\d+|\d+(?:st|nd|rd|th)\b|\d+(?:\.\d+)?|[a-z]+(?:'[a-z]+)?|\u21d2|[.,;:!?=()/|\n]"
)
HYPHEN_WORDS = (
    (r"\b(?:middle|mid|medium)[- ]sized?\b", "medium"),
    (r"\bsmall[- ]sized?\b", "small"),
    (r"\b(?:big|large)[- ]sized?\b", "big"),
    (r"\bleft[- ]most\b", "leftmost"), (r"\bright[- ]most\b", "rightmost"),
    (r"\btop[- ]most\b", "topmost"), (r"\bbottom[- ]most\b", "bottommost"),
    (r"\bleft[- ]hand\b", "lefthand"), (r"\bright[- ]hand\b", "righthand"),
    (r"\bup[- ]?top\b", "top"),
    (r"\b(?:toothed|tooth|teeth|spiky|notched) (?=(?:wheel|cog|gear|disc|disk)s?\b)", ""),
    (r"\bbar[- ]shaped\b", "bar"), (r"\b(?:wheel|gear|cog)[- ]shaped\b", "gear"),
    (r"\b(?:take|have|get) a (?:quick |closer |good )?look\b", "look"),  # seeing, no step
    (r"\ball the way (?:over )?(?=(?:on|to|at|in|up|down|back|out)\b)", ""),  # not "all" parts
    (r"\bnorth[- ]?(east|west)\b", r"top \1"), (r"\bsouth[- ]?(east|west)\b", r"bottom \1"),
    (r"\b(biggest|largest) first,? (?:and )?(?:then )?(?:down |all the way )?to the "
     r"(?:smallest|tiniest)(?: one)?\b", "biggest to smallest"),
    (r"\b(smallest|tiniest) first,? (?:and )?(?:then )?(?:up |all the way )?to the "
     r"(?:biggest|largest)(?: one)?\b", "smallest to biggest"),
    (r"\b(?:furthest|farthest|furthermost|lowest|most) down\b", "bottommost"),
    (r"\b(?:furthest|farthest|furthermost|highest|most) up\b", "topmost"),
    (r"\brow (?:along|at|across|on) the (top|bottom|back|front|near|far)\b", r"\1 row"),
    (r"\bcolumn (?:along|at|down|on|up) the (left|right)\b", r"\1 column"),
    (r"(?<!bottom )(?<!top )\b(left|right) up\b", r"\1 top"),  # "right up": a corner, but
    (r"(?<!bottom )(?<!top )\b(left|right) down\b", r"\1 bottom"),  # "from the bottom right up"
    # is a sort
    (r"\b(?:half ?way (?:down|up)|(?:middle|mid|half) height|mid[- ]?way (?:down|up))\b",
     "middle"),  # "left edge, halfway down": the middle of the left side
    (r"\b(?:right|just|directly|straight) (after|before)\b", r"immediately \1"),  # not a side
    (r"\b(goes|comes|go|come) (?:in )?between(?: them| those two| the two| these two)?"
     r"(?=\s*(?:[.,;!?]|$))", r"\1 in"),  # "the pin goes in between": a step, not a place
)


ARRANGEMENT = re.compile(
    r"\b(?:one (?:behind|above|below|under|beneath|over|after|in front of|next to|beside) "
    r"(?:the )?(?:other|another)|(?:next to|beside|behind) each other|side by side"
    r"|in a (?:row|line|column)|in a line)\b")
"""How the parts stand as a whole ("three parts stand one behind the other"): no part's place."""


@lru_cache(maxsize=8)
def phrase_re(phrases: tuple[tuple[str, str], ...]) -> re.Pattern[str]:
    alternatives = "|".join(re.escape(p) for p, _ in phrases)  # longest first
    return re.compile(rf"(?<![\w-])(?:{alternatives})(?![\w-])")


class Comparative(str):
    """A size said as a comparison ("the smaller one" → ``Comparative("small")``): equal to the
    size token, but it picks the smaller (or bigger) of two named parts rather than naming a
    catalog size."""

    __slots__ = ()


COMPARATIVES = frozenset({"smaller", "littler", "tinier", "bigger", "larger", "greater"})


class PluralNoun(str):
    """A part noun the operator said in the plural ("gears" → ``PluralNoun("gear")``): equal to
    the singular token everywhere, but an instruction that names a kind so ("assemble the gears",
    "gears first, big then medium") speaks of several parts."""

    __slots__ = ()


_PLURAL_KINDS = frozenset({"gears", "cogs", "pins", "pegs", "dowels"})


def plural(word: str) -> str:
    if word in _PLURAL_KINDS:
        return PluralNoun(word[:-1])
    if word in ("ones", "parts", "pieces", "objects", "items", "rows", "columns", "bolts",
                "screws", "nuts", "washers", "springs"):
        return word[:-1]
    return word


def plain(text: str) -> str:
    """``text`` as quotes are compared: lower case, single spaces, no end punctuation."""
    return " ".join(text.lower().split()).strip(" .,;:")


@lru_cache(maxsize=8)
def vocabulary_for(catalog: Catalog) -> Vocabulary:
    return Vocabulary.from_catalog(catalog)
