"""Natural operator messages generated from a scene's ground truth (seeded, reproducible).

:func:`request` describes each part to assemble by one cue that is *clearly* true in the image
(margins of 40 px, twice the grounder's tolerances, so a phrase never rests on a near tie), picked
at random among the families an operator uses: ids on the overlay, sides and extremes, corners,
ordinals from a side, the middle, rows, relations to a part already described (right of, above,
next to, between), size ranks. Part names vary by synonym (big/large, round/circular,
square/rectangle, peg/pin, cog/gear, little/tiny, middle-sized) and are shortened when the short
form is unique ("the gear"); the instruction varies in ordering language (first/then/finally,
lists, numbered lists, before/after, "in that order") and its place (before or after the
classification, or mixed into it); a few words get typos.

The requests that must be answered with a question are built in :mod:`covillm.synth.impossible`.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable
from dataclasses import dataclass

from covillm.grounding import places, spatial
from covillm.grounding.language import (
    ExplicitId,
    Extreme,
    Ordinal,
    Region,
    Relation,
    RelationKind,
    RowMember,
    Side,
    Superlative,
)
from covillm.synth.names import name_variant, short_name
from covillm.synth.noise import names_at, noise, quotes_at, verbatim
from covillm.synth.scenes import Scene

STRICT_PX = 40.0
@dataclass(frozen=True)
class Request:
    """Operator messages and the expected answer: steps, or ``None`` for a question."""

    messages: list[str]
    expected: list[tuple[str, int]] | None
    kind: str = "plan"
    # (component, canonical location phrase) in the order the words describe the parts; the
    # phrase is one that :func:`covillm.grounding.spatial.singled_out` lists for the part's
    # detection, or ``"id N"`` where the words name the id
    where: tuple[tuple[str, str], ...] = ()
    # per instructed part, in order, the name (or id) the instruction uses for it, verbatim
    # (typos and case as in ``messages``)
    said: tuple[str, ...] = ()
    # per entry of ``where``, the words that describe that part (a clause), verbatim
    quotes: tuple[str, ...] = ()
    family: str = "templates"  # the phrase family (:data:`covillm.synth.families.FAMILIES`)


@dataclass(frozen=True)
class Cue:
    np: str  # noun phrase: "the leftmost part"
    pred: str  # predicate: "on the far left"
    family: str
    relational: bool = False
    refs: tuple[str, ...] = ()  # the parts a relational cue names
    canon: str = ""  # the same place in the localization list's words ("leftmost", "above #2")


_PREPOSITIONS = ("on", "at", "in", "to", "above", "below", "under", "beneath", "next", "beside",
                 "between", "closest", "furthest")


def _cues(scene: Scene, target: int, placed: dict[int, str], rng: random.Random,
          named: list[str]) -> list[Cue]:
    pts = spatial.points_of(scene.detections)
    by_id = {p.id: p for p in pts}
    t = by_id[target]
    n = len(pts)
    out: list[Cue] = []
    i = target
    out.append(Cue(rng.choice([f"part {i}", f"#{i}", f"number {i}", f"the part labelled {i}",
                               f"object {i}", f"detection {i}"]),
                   rng.choice([f"part {i}", f"number {i}", f"#{i}"]), "id",
                   canon=places.text((ExplicitId(i),))))
    sides = {
        "left": (["the leftmost part", "the one on the far left", "the part furthest to the left",
                  "the left-most one", "the piece on the left"],
                 ["on the far left", "the leftmost one", "on the left", "furthest to the left"]),
        "right": (["the rightmost part", "the one on the far right", "the right-most piece",
                   "the part furthest to the right", "the one on the right"],
                  ["on the far right", "the rightmost one", "on the right"]),
        "top": (["the topmost part", "the highest one", "the one at the top",
                 "the uppermost piece"], ["at the top", "the highest one", "the topmost part"]),
        "bottom": (["the lowest part", "the one at the bottom", "the bottom-most one"],
                   ["at the bottom", "the lowest one", "the bottom-most part"]),
    }
    for side, (nps, preds) in sides.items():
        if spatial.extreme(pts, side, STRICT_PX) == [target]:
            out.append(Cue(rng.choice(nps), rng.choice(preds), "extreme",
                           canon=places.text((Extreme(Side(side)),))))
    u_mid = (min(p.u for p in pts) + max(p.u for p in pts)) / 2
    v_mid = (min(p.v for p in pts) + max(p.v for p in pts)) / 2
    for v in ("top", "bottom"):
        for h in ("left", "right"):
            if n < 3:
                continue
            if spatial.anchored(pts, h, v, STRICT_PX) != [target]:
                continue
            if (t.u > u_mid) != (h == "right") or (t.v > v_mid) != (v == "bottom"):
                continue
            vv = rng.choice([v, "upper" if v == "top" else "lower"])
            out.append(Cue(
                rng.choice([f"the one at the {vv} {h}", f"the {vv}-{h} part",
                            f"the part in the {vv} {h} corner", f"the {vv} {h} one"]),
                rng.choice([f"at the {vv} {h}", f"in the {vv}-{h} corner", f"in the {vv} {h}"]),
                "corner", canon=places.text((Region(h, v),))))
    for side in ("left", "right", "top", "bottom"):
        for k in range(2, n):
            if spatial.ranked(pts, side, k, STRICT_PX) == [target]:
                nth = {2: rng.choice(["second", "2nd"]), 3: rng.choice(["third", "3rd"])}.get(
                    k, f"{k}th")
                out.append(Cue(rng.choice([f"the {nth} from the {side}",
                                           f"the {nth} part from the {side}",
                                           f"the {nth} one from the {side}"]),
                               f"{nth} from the {side}", "ordinal",
                               canon=places.text((Ordinal(k, Side(side)),))))
    if n >= 3 and spatial.anchored(pts, None, None, STRICT_PX) == [target]:
        # the middle only when it is clearly between the others on one axis
        us = sorted(p.u for p in pts)
        vs = sorted(p.v for p in pts)
        if (us[0] + STRICT_PX < t.u < us[-1] - STRICT_PX) or (
            vs[0] + STRICT_PX < t.v < vs[-1] - STRICT_PX
        ):
            out.append(Cue(rng.choice(["the one in the middle", "the middle part",
                                       "the part in the centre", "the one in the center"]),
                           rng.choice(["in the middle", "in the centre", "in the center"]),
                           "middle", canon="middle"))
    rows = spatial.lines(pts, "row", STRICT_PX)
    if 2 <= len(rows) <= 3 and all(
        min(p.v for p in b) - max(p.v for p in a) > 2 * STRICT_PX
        for a, b in itertools.pairwise(rows)
    ):
        for r_idx, row in enumerate(rows):
            if target not in {p.id for p in row} or len(row) < 2:
                continue
            rname = "top" if r_idx == 0 else ("bottom" if r_idx == len(rows) - 1 else "middle")
            for h in ("left", "right"):
                if spatial.extreme(row, h, STRICT_PX) == [target]:
                    out.append(Cue(f"the {h} one in the {rname} row",
                                   f"in the {rname} row on the {h}", "row",
                                   canon=places.text((RowMember("row", rname), Extreme(Side(h))))))
    for ref_id, ref_name in placed.items():
        ref = by_id[ref_id]
        ref_text = "the " + short_name(rng, ref_name, named)
        for rel, nps, preds in (
            ("right", ["the part to the right of {r}", "the one right of {r}"],
             ["to the right of {r}", "right of {r}"]),
            ("left", ["the part to the left of {r}", "the one left of {r}"],
             ["to the left of {r}", "left of {r}"]),
            ("above", ["the part above {r}", "the one above {r}"], ["above {r}"]),
            ("below", ["the part below {r}", "the one under {r}", "the piece beneath {r}"],
             ["below {r}", "under {r}", "beneath {r}"]),
        ):
            if spatial.relation(pts, ref, rel, STRICT_PX, STRICT_PX) == [target] and \
                    _clearly_dominant(t, ref, rel):
                out.append(Cue(rng.choice(nps).format(r=ref_text),
                               rng.choice(preds).format(r=ref_text), "relation", True,
                               (ref_name,), canon=places.text((Relation(_KIND[rel], (ref_id,)),))))
        if spatial.nearest(pts, ref, 2 * STRICT_PX) == [target]:
            out.append(Cue(rng.choice(["the one next to {r}", "the part closest to {r}",
                                       "the piece beside {r}"]).format(r=ref_text),
                           rng.choice(["next to {r}", "beside {r}", "closest to {r}"]).format(
                               r=ref_text), "near", True, (ref_name,),
                           canon=places.text((Relation(RelationKind.NEAR, (ref_id,)),))))
    if len(placed) >= 2:
        (a_id, a_name), (b_id, b_name) = list(placed.items())[:2]
        if spatial.between(pts, by_id[a_id], by_id[b_id], STRICT_PX) == [target]:
            a = "the " + short_name(rng, a_name, named)
            b = "the " + short_name(rng, b_name, named)
            lo, hi = sorted((a_id, b_id))
            out.append(Cue(f"the one between {a} and {b}", f"between {a} and {b}", "between",
                           True, (a_name, b_name),
                           canon=places.text((Relation(RelationKind.BETWEEN, (lo, hi)),))))
    for largest, words in ((True, ["the biggest part", "the largest one"]),
                           (False, ["the smallest part", "the tiniest piece"])):
        if n >= 2 and spatial.by_size(pts, largest, 1, 0.3) == [target]:
            out.append(Cue(rng.choice(words), rng.choice(words), "size",
                           canon=places.text((Superlative(largest),))))
    return out


_EXTREME = {side.value: words for side, words in places.MOST.items()}
"""The list's extreme of each side ("leftmost"), by the side's name."""
_KIND = {"right": RelationKind.RIGHT_OF, "left": RelationKind.LEFT_OF, "above": RelationKind.ABOVE,
         "below": RelationKind.BELOW}


def _ranked_canon(side: str, k: int, n: int) -> str:
    """The place of the ``k``-th of ``n`` parts counted from ``side`` ("left" or "top")."""
    if k == 1:
        return _EXTREME[side]
    if k == n:
        return _EXTREME["right" if side == "left" else "bottom"]
    return places.text((Ordinal(k, Side(side)),))


def _clearly_dominant(t: spatial.Point, ref: spatial.Point, rel: str) -> bool:
    """A human says "right of" when the offset is mostly horizontal (within ~35°)."""
    du, dv = t.u - ref.u, t.v - ref.v
    along = {"right": du, "left": -du, "above": -dv, "below": dv}[rel]
    across = abs(dv) if rel in ("right", "left") else abs(du)
    return along > STRICT_PX and across < 0.7 * along


def _cap(s: str) -> str:
    return s[:1].upper() + s[1:]


def classification(rng: random.Random, name: str, cue: Cue) -> str:
    templates: list[Callable[[], str]] = [
        lambda: f"{_cap(cue.np)} is the {name}",
        lambda: f"{_cap(cue.np)} is a {name}",
        lambda: f"The {name} is {cue.pred}",
        lambda: f"{_cap(cue.np)}: {name}",
        lambda: f"{_cap(cue.np)} = {name}",
        lambda: f"The {name} sits {cue.pred}" if cue.pred.split()[0] in
        ("on", "at", "in", "to", "above", "below", "under", "beneath", "next", "beside",
         "between", "right", "left", "closest") else f"The {name} is {cue.pred}",
    ]
    return rng.choice(templates)()


def instruction(rng: random.Random, names: list[str]) -> str:
    n = len(names)
    the = [f"the {x}" for x in names]
    options: list[Callable[[], str]] = [
        lambda: f"Assemble {the[0]} first, " + ", ".join(f"then {x}" for x in the[1:]),
        lambda: "Assemble " + (", ".join(the[:-1]) + f" and {the[-1]}" if n > 1 else the[0]),
        lambda: "Please install " + ", ".join(the) + " in that order",
        lambda: f"First {the[0]}, " + "".join(f"next {x}, " for x in the[1:-1])
        + (f"finally {the[-1]}" if n > 1 else ""),
        lambda: f"Start with {the[0]}" + "".join(f", followed by {x}" for x in the[1:]),
        lambda: "Order: " + ", ".join(names),
        lambda: "Sequence: " + " -> ".join(names),
        lambda: "\n".join(f"{k}. {x}" for k, x in enumerate(names, start=1)),
        lambda: "Put in " + ", then ".join(the),
    ]
    if n == 2:
        options += [lambda: f"Put in {the[0]} before {the[1]}",
                    lambda: f"Assemble {the[1]} after {the[0]}",
                    lambda: f"Do {the[0]} first and {the[1]} last"]
    return rng.choice(options)()


def describe(rng: random.Random, scene: Scene, instructed: list[str]
              ) -> list[tuple[str, Cue]] | None:
    """One cue per instructed part (absolute cues first so relations have references)."""
    placed: dict[int, str] = {}
    out: list[tuple[str, Cue]] = []
    todo = list(instructed)
    rng.shuffle(todo)
    named = list(instructed)
    for comp in todo:
        cues = _cues(scene, scene.id_of(comp), placed, rng, named)
        if not cues:
            return None
        families = sorted({c.family for c in cues})
        fam = rng.choice(families)
        cue = rng.choice([c for c in cues if c.family == fam])
        out.append((comp, cue))
        placed[scene.id_of(comp)] = comp
    return out


def request(scene: Scene, rng: random.Random, typo_rate: float = 0.25) -> Request:
    """A solvable request for ``scene`` (all of its parts, in ``scene.order``)."""
    instructed = list(scene.order)
    described = describe(rng, scene, instructed)
    assert described is not None  # an id cue always exists
    named = list(instructed)
    style = rng.random()
    sentences: list[str] = []
    listing = _listing(rng, scene, instructed)
    if listing is not None and style < 0.1:
        # "From left to right: the small gear, the big pin, ..."
        text_, side, order, quotes = listing
        short = [short_name(rng, c, named) for c in instructed]
        text = text_ + " " + instruction(rng, short) + "."
        where = tuple((c, _ranked_canon(side, k, len(order))) for k, c in enumerate(order, 1))
        noisy = noise(rng, text, typo_rate)
        return Request([noisy], [(c, scene.id_of(c)) for c in instructed], where=where,
                       said=verbatim(text, noisy, names_at(text, short, len(text_))),
                       quotes=verbatim(text, noisy, quotes_at(text, quotes)))
    if style > 0.88 and len(instructed) >= 2:
        # a dialogue: the first message leaves one part unplaced, the answer places it
        referenced = {r for _, q in described for r in q.refs}
        free = [(c, q) for c, q in described if not q.relational and c not in referenced]
        if free:
            held_comp, held_cue = rng.choice(free)
            rest = [(c, q) for c, q in described if c != held_comp]
            sents = [classification(rng, name_variant(rng, c), q) for c, q in rest]
            cls = ". ".join(sents)
            # the held part is named in full: its short name would have nothing to stand for
            short = [name_variant(rng, c) if c == held_comp or rng.random() < 0.5
                     else short_name(rng, c, named)
                     for c in instructed]
            first = (cls + ". " if cls else "") + instruction(rng, short) + "."
            held = (_cap(held_cue.np) if rng.random() < 0.4 and not held_cue.relational
                    else classification(rng, name_variant(rng, held_comp), held_cue))
            answer = held + "."
            where = tuple((c, q.canon) for c, q in [*rest, (held_comp, held_cue)])
            noisy = noise(rng, first, typo_rate)
            return Request([noisy, answer], [(c, scene.id_of(c)) for c in instructed],
                           where=where,
                           said=verbatim(first, noisy, names_at(first, short, len(cls))),
                           quotes=(*verbatim(first, noisy, quotes_at(first, sents)), held))
    if style < 0.2 and not any(c.relational for _, c in described):
        # mixed: "Pick the small gear on the left first, then ..."
        by_comp = dict(described)
        parts, said = [], []
        for c in instructed:
            bare = by_comp[c].pred.split()[0] in _PREPOSITIONS and rng.random() < 0.7
            said.append(name_variant(rng, c))
            parts.append(f"the {said[-1]} {by_comp[c].pred}" if bare
                         else f"the {said[-1]} ({by_comp[c].pred})")
        verb = rng.choice(["Pick", "Assemble", "Take", "Install"])
        text = f"{verb} {parts[0]} first" + "".join(f", then {p}" for p in parts[1:]) + "."
        sentences.append(text)
        where = tuple((c, by_comp[c].canon) for c in instructed)
        quotes = list(parts)
        instr = ""  # the names are in the one sentence
    else:
        where = tuple((c, q.canon) for c, q in described)
        for comp, cue in described:
            sentences.append(classification(rng, name_variant(rng, comp), cue))
        quotes = list(sentences)
        short = [short_name(rng, c, named) if rng.random() < 0.5 else name_variant(rng, c)
                 for c in instructed]
        instr = instruction(rng, short)
        said = list(short)
        if all(c.family == "id" for _, c in described) and rng.random() < 0.4:
            ids = [str(scene.id_of(c)) for c in instructed]
            said = ids
            instr = rng.choice([f"Assemble {', then '.join(ids)}",
                                f"Assemble {', '.join(ids)} in that order",
                                f"Go {', '.join(ids)}"])
        joiner = rng.choice([". ", ". ", "; ", ", "])
        cls = joiner.join(sentences) + "."
        sentences = [cls, instr + "."] if rng.random() < 0.7 else [instr + ".", cls]
        if "\n" in instr:
            sentences = [cls, instr]
    text = " ".join(sentences)
    noisy = noise(rng, text, typo_rate)
    begin = text.find(instr)
    return Request([noisy], [(c, scene.id_of(c)) for c in instructed], where=where,
                   said=verbatim(text, noisy, names_at(text, said, begin)),
                   quotes=verbatim(text, noisy, quotes_at(text, quotes)))


def _listing(rng: random.Random, scene: Scene, instructed: list[str]
             ) -> tuple[str, str, list[str], list[str]] | None:
    """ "From left to right: A, B, C." when every part is clearly apart along that axis."""
    if len(instructed) != len(scene.detections.detections) or len(instructed) < 2:
        return None
    side = rng.choice(["left", "top"])
    key = (lambda c: pixel_of(scene, c)[0]) if side == "left" else (lambda c: pixel_of(scene, c)[1])
    order = sorted(instructed, key=key)
    if any(key(b) - key(a) <= STRICT_PX for a, b in itertools.pairwise(order)):
        return None
    words = ("From left to right" if side == "left" else "From top to bottom")
    names = [f"the {name_variant(rng, c)}" for c in order]
    return f"{words}: {', '.join(names[:-1])} and {names[-1]}.", side, order, names


def pixel_of(scene: Scene, component: str) -> tuple[float, float]:
    """The overlay pixel of ``component``'s detection in ``scene``."""
    d = scene.detections.by_id(scene.id_of(component))
    return d.pixel
