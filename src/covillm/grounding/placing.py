"""Whether a place phrase of the localization list says what the operator's words say.

The localization list gives each detection the phrases that single it out
(:func:`covillm.grounding.spatial.singled_out`). A planner that writes "this clause is about
detection 3, because it is the ``2nd from top``" can be held to its quote: after the vocabulary's
normalization (:func:`covillm.grounding.tokens.tokenize`: "second" and "2nd", "upper" and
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
``<h> in <r> row``     the side and the row's name (a clause that says "row" is only a row's
                       end, one that says "corner" only a corner)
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
from covillm.grounding import places
from covillm.grounding.clauses import Spans, clauses
from covillm.grounding.language import (
    ExplicitId,
    Extreme,
    Ordinal,
    Region,
    Relation,
    RowMember,
    Side,
    Superlative,
)
from covillm.grounding.naming import names_in
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import ORDINALS, plain, vocabulary_for

_SIDES = frozenset(s.value for s in Side)
_LISTING = re.compile(r"from ([a-z]+) to ([a-z]+)\s*:\s*([^.;:\n]+)", re.IGNORECASE)


def listed_rank(said: str, words: str, catalog: Catalog | None = None
                ) -> tuple[str, int, int] | None:
    """``(side, k, n)`` when ``said`` is the ``k``-th of ``n`` names listed in ``words`` as
    "From <side> to <other side>: A, B and C" (with ``catalog``, a side's typo repaired by its
    vocabulary: "From left to rgiht"); ``None`` when it is not such a name."""
    q = plain(said)
    for side, spans in _listings(words, catalog):
        items = [plain(words[b:e]) for b, e in spans]
        if q in items:
            return side, items.index(q) + 1, len(items)
    return None


_ITEM_BREAK = re.compile(r",\s*(?:and\s+)?|\s+and\s+")


@lru_cache(maxsize=256)
def _listings(words: str, catalog: Catalog | None) -> tuple[tuple[str, Spans], ...]:
    """Per listing "From <side> to <other side>: A, B and C" of ``words``: the side it counts
    from and the spans of its names (at least two)."""
    repair = vocabulary_for(catalog).repair if catalog is not None else str
    out = []
    for m in _LISTING.finditer(words):
        side, other = (repair(w.lower()) for w in m.group(1, 2))
        if side not in _SIDES or Side(side).opposite.value != other:
            continue
        spans, begin = [], m.start(3)
        for cut in [*_ITEM_BREAK.finditer(words, m.start(3), m.end(3)), None]:
            end = m.end(3) if cut is None else cut.start()
            if words[begin:end].strip():
                spans.append((begin, end))
            begin = m.end(3) if cut is None else cut.end()
        if len(spans) >= 2:
            out.append((side, tuple(spans)))
    return tuple(out)


def rank_phrases(side: str, k: int, n: int) -> set[str]:
    """The localization phrases of the ``k``-th of ``n`` parts counted from ``side``."""
    near = Side(side)
    far, j = near.opposite, n + 1 - k
    out = {places.text((Ordinal(k, near),)), places.text((Ordinal(j, far),))}
    if k == 1:
        out.add(places.text((Extreme(near),)))
    if j == 1:
        out.add(places.text((Extreme(far),)))
    return out


_PLACE_WORDS = {"left", "right", "top", "bottom", "middle", "biggest", "smallest", "rightof",
                "leftof", "above", "below", "near", "between", "row", "corner"}


@lru_cache(maxsize=4096)
def _tokens(said: str, catalog: Catalog) -> list[str]:
    return tokenize(said, vocabulary_for(catalog))


def _of_place(token: str) -> bool:
    return token in _PLACE_WORDS or token in ORDINALS or bool(re.fullmatch(r"id\d+", token))


def says_place(said: str, catalog: Catalog) -> bool:
    """Whether a clause says where a part lies: a side, row, corner, relation, size extreme,
    ordinal (but "first", which orders steps) or detection number."""
    return any(_of_place(t) and t != "first" for t in _tokens(said, catalog))


@lru_cache(maxsize=256)
def placed_clauses(words: str, catalog: Catalog) -> Spans:
    """The spans ``(begin, end)`` of the clauses of ``words``
    (:func:`~covillm.grounding.clauses.clauses`) that say a place (:func:`says_place`), and
    of the names a listing places (:func:`listed_rank`), in order: each describes a part."""
    out = [(b, e) for b, e in clauses(words) if says_place(words[b:e], catalog)]
    out += [span for _, spans in _listings(words, catalog) for span in spans]
    return tuple(sorted(set(out)))


def anchors(where: str) -> tuple[int, ...]:
    """The detections a relative phrase is relative to ("between #1 and #3" → (1, 3))."""
    return places.anchors(places.parse(where))


def _says(place: places.Place | None, toks: list[str], ords: set[int]) -> bool:
    """Whether the clause's tokens ``toks`` (ordinals ``ords``) say ``place`` (table above)."""
    if place is not None and isinstance(place[0], ExplicitId):
        return f"id{place[0].id}" in toks
    if ("row" in toks and not _is_row_end(place)) or (
            "corner" in toks and not _is_corner(place)):
        return False  # "in the top row on the right" is a row's end, not the rightmost
    match place:
        case (Extreme(side=side),):
            return side.value in toks and not ords - {1}
        case (Superlative(largest=largest),):
            return ("biggest" if largest else "smallest") in toks
        case (Region(horizontal=None, vertical=None),):
            return "middle" in toks
        case (Ordinal(k=k, side=side),):
            return k in ords and side.value in toks
        case (Region(horizontal=str(h), vertical=str(v)),):
            return h in toks and v in toks
        case (RowMember(line=str(row)), Extreme(side=side)):
            return side.value in toks and row in toks
        case (Relation(kind=kind),):
            return kind.value in toks
    return True


def _is_row_end(place: places.Place | None) -> bool:
    return bool(place) and isinstance(place[0], RowMember)  # type: ignore[index]


def _is_corner(place: places.Place | None) -> bool:
    return bool(place) and isinstance(place[0], Region) and place[0].horizontal is not None  # type: ignore[index]


def may_place(said: str, where: str, catalog: Catalog,
              bound: Mapping[int, str] | None = None, words: str = "",
              component: str | None = None) -> bool:
    """Whether ``where`` says what the clause ``said`` says (table above). ``bound``: the
    components the trace has given detections so far; an anchor ``#r`` in it must be a part
    the clause names. ``component``: the part the clause describes, given while a trace is
    written part by part; then an anchor not yet bound is ruled out while a part the clause
    names as an anchor (a name that cannot be ``component``) is bound elsewhere: "the one above
    the gear" with the gear already at ``#2`` is ``above #2``, not above a part still to come.
    ``words``: all the operator said, for a name in a listing."""
    if words:
        rank = listed_rank(said, words, catalog)
        if rank is not None:
            return where in rank_phrases(*rank)
    vocab = vocabulary_for(catalog)
    toks = _tokens(said, catalog)
    if not any(_of_place(t) for t in toks):
        return True  # the clause says nothing of a place ("From left to right: A, B, C")
    ords = {ORDINALS[t] for t in toks if t in ORDINALS}
    place = places.parse(where)
    if not _says(place, toks, ords):
        return False
    names = names_in(toks, vocab, catalog)
    known = bound or {}
    around = places.anchors(place)
    for r in around:
        part = known.get(r)
        if part is not None and f"id{r}" not in toks and not any(part in n for n in names):
            return False
    if component is not None and any(r not in known and f"id{r}" not in toks for r in around):
        others = [n for n in names if component not in n]
        if any(b not in around and any(c in n for n in others) for b, c in known.items()):
            return False
    return True
