"""Whether a place phrase of the localization list says what the operator's words say.

The localization list gives each detection the phrases that single it out
(:func:`covillm.grounding.spatial.singled_out`). A planner that writes "this clause is about
detection 3, because it is the ``2nd from top``" can be held to its quote: after the vocabulary's
normalization (:func:`covillm.grounding.vocabulary.tokenize`: "second" and "2nd", "upper" and
"top", "to the right of" → ``rightof``, "#3" and "part 3" → ``id3``), the phrase's words must be
in the clause:

=====================  ================================================================
phrase                 the clause has
=====================  ================================================================
``id N``               ``idN``
``leftmost`` …         the side, and no ordinal beyond the first ("second from the top" is
                       not the top-most)
``kth from <side>``    the ordinal *k* and the side
``<v>-<h> corner``     both sides
``middle``             ``middle``
``<h> in <r> row``     the side and the row's name
``largest``            ``biggest`` (``smallest``: ``smallest``)
``right of #r`` …      the relation (``rightof``, ``leftof``, ``above``, ``below``, ``near``,
                       ``between``), and it names the part at ``#r`` (or says ``idr``)
=====================  ================================================================

A name listed in "From left to right: A, B, C" (or right to left, top to bottom, bottom to top)
takes its place from the list: the *k*-th of *n* is the ``kth from <side>`` (the extreme for the
first and the last), counted from either end (:func:`listed_rank`). Any other clause that says
nothing of a place fits any phrase. The check only rules out; it never says which detection a
clause means.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from functools import lru_cache

from covillm.catalog import Catalog
from covillm.grounding.naming import names_in
from covillm.grounding.spatial import ordinal
from covillm.grounding.vocabulary import ORDINALS, plain, tokenize, vocabulary_for

_RANKED = re.compile(r"(\d+)(?:st|nd|rd|th) from (left|right|top|bottom)")
_EXTREME = {"leftmost": "left", "rightmost": "right", "top-most": "top", "bottom-most": "bottom"}
_CORNER = re.compile(r"(top|bottom)-(left|right) corner")
_ROW = re.compile(r"(left|right) in (top|middle|bottom) row")
_SIZE = {"largest": "biggest", "smallest": "smallest"}
_RELATION = re.compile(r"(right of|left of|above|below|next to) #(\d+)")
_BETWEEN = re.compile(r"between #(\d+) and #(\d+)")
_REL_TOKEN = {"right of": "rightof", "left of": "leftof", "above": "above", "below": "below",
              "next to": "near"}
_LISTING = re.compile(r"from (left to right|right to left|top to bottom|bottom to top)\s*:\s*"
                      r"([^.;:\n]+)", re.IGNORECASE)
_OPPOSITE = {"left": "right", "right": "left", "top": "bottom", "bottom": "top"}
_MOST = {side: word for word, side in _EXTREME.items()}  # "left" → "leftmost"


def listed_rank(said: str, words: str) -> tuple[str, int, int] | None:
    """``(side, k, n)`` when ``said`` is the ``k``-th of ``n`` names listed in ``words`` as
    "From <side> to <other side>: A, B and C"; ``None`` when it is not such a name."""
    q = plain(said)
    for m in _LISTING.finditer(words):
        items = [plain(x) for x in re.split(r",\s*(?:and\s+)?|\s+and\s+", m.group(2))]
        items = [x for x in items if x]
        if q in items and len(items) >= 2:
            return m.group(1).split()[0].lower(), items.index(q) + 1, len(items)
    return None


def rank_phrases(side: str, k: int, n: int) -> set[str]:
    """The localization phrases of the ``k``-th of ``n`` parts counted from ``side``."""
    other, j = _OPPOSITE[side], n + 1 - k
    out = {f"{ordinal(k)} from {side}", f"{ordinal(j)} from {other}"}
    if k == 1:
        out.add(_MOST[side])
    if j == 1:
        out.add(_MOST[other])
    return out


_PLACE_WORDS = {"left", "right", "top", "bottom", "middle", "biggest", "smallest", "rightof",
                "leftof", "above", "below", "near", "between", "row", "corner"}


@lru_cache(maxsize=4096)
def _tokens(said: str, catalog: Catalog) -> list[str]:
    return tokenize(said, vocabulary_for(catalog))


def anchors(where: str) -> tuple[int, ...]:
    """The detections a relative phrase is relative to ("between #1 and #3" → (1, 3))."""
    m = _RELATION.fullmatch(where)
    if m:
        return (int(m.group(2)),)
    m = _BETWEEN.fullmatch(where)
    return (int(m.group(1)), int(m.group(2))) if m else ()


def may_place(said: str, where: str, catalog: Catalog,
              bound: Mapping[int, str] | None = None, words: str = "") -> bool:
    """Whether ``where`` says what the clause ``said`` says (table above). ``bound``: the
    components the trace has given detections so far; an anchor ``#r`` in it must be a part
    the clause names (an anchor not yet bound is not checked). ``words``: all the operator
    said, for a name in a listing."""
    if words:
        rank = listed_rank(said, words)
        if rank is not None:
            return where in rank_phrases(*rank)
    vocab = vocabulary_for(catalog)
    toks = _tokens(said, catalog)
    if not any(t in _PLACE_WORDS or t in ORDINALS or re.fullmatch(r"id\d+", t) for t in toks):
        return True  # the clause says nothing of a place ("From left to right: A, B, C")
    ords = {ORDINALS[t] for t in toks if t in ORDINALS}
    if where.startswith("id "):
        return f"id{where[3:]}" in toks
    if where in _EXTREME:
        return _EXTREME[where] in toks and not ords - {1}
    if where in _SIZE:
        return _SIZE[where] in toks
    if where == "middle":
        return "middle" in toks
    for pattern in (_RANKED, _CORNER, _ROW):
        m = pattern.fullmatch(where)
        if m:
            a, b = m.group(1), m.group(2)
            if pattern is _RANKED:
                return int(a) in ords and b in toks
            return a in toks and b in toks
    m = _RELATION.fullmatch(where)
    if m and _REL_TOKEN[m.group(1)] not in toks:
        return False
    if not m and _BETWEEN.fullmatch(where) and "between" not in toks:
        return False
    names = names_in(toks, vocab, catalog)
    for r in anchors(where):
        part = (bound or {}).get(r)
        if part is not None and f"id{r}" not in toks and not any(part in n for n in names):
            return False
    return True
