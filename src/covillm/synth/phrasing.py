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

:func:`impossible` builds requests that must be answered with a question: an unknown part, no
instruction, a contradiction, an ambiguous name or location, a cue that points at nothing, an
instructed part never located.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable
from dataclasses import dataclass

from covillm.catalog import Catalog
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
from covillm.synth.scenes import Scene, build_scene

STRICT_PX = 40.0
IMPOSSIBLE_KINDS = ("unknown_part", "no_instruction", "contradiction", "ambiguous_reference",
                    "ambiguous_location", "no_match", "unnamed_instructed")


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


_SIZE = {"small": ["small", "small", "little", "tiny"], "medium": ["medium", "medium",
         "middle-sized", "mid-size"], "big": ["big", "big", "large"]}
_SHAPE = {"circular": ["circular", "round", "round"], "rectangular": ["rectangular", "square",
          "rectangle"]}
_NOUN = {"gear": ["gear", "gear", "gear", "cog"], "pin": ["pin", "pin", "pin", "peg"]}
_TYPO_WORDS = ("rectangular", "circular", "assemble", "leftmost", "rightmost", "medium", "bottom",
               "right", "small", "gear", "install", "second", "third", "between", "smallest",
               "biggest", "middle", "finally", "round", "square", "insert", "after", "before")


_PREPOSITIONS = ("on", "at", "in", "to", "above", "below", "under", "beneath", "next", "beside",
                 "between", "closest", "furthest")


def name_variant(rng: random.Random, component: str) -> str:
    words = component.split()
    size, rest = words[0], words[1:]
    out = [rng.choice(_SIZE[size])]
    if len(rest) == 2:
        out.append(rng.choice(_SHAPE[rest[0]]))
    noun = rest[-1]
    out.append(rng.choice(_NOUN[noun]))
    return " ".join(out)


def short_name(rng: random.Random, component: str, named: list[str]) -> str:
    """A shorter name when it still fits only ``component`` among ``named``; else a variant."""
    words = component.split()
    options = []
    cat = " ".join(words[1:])
    if sum(1 for n in named if n.endswith(cat)) == 1:
        options.append(" ".join(words[1:]) if len(words) == 3 else words[-1])
        if len(words) == 3:
            options.append(f"{rng.choice(_SHAPE[words[1]])} {rng.choice(_NOUN[words[2]])}")
    if sum(1 for n in named if n.split()[-1] == words[-1]) == 1:
        options.append(rng.choice(_NOUN[words[-1]]))
    if options and rng.random() < 0.6:
        return rng.choice(options)
    return name_variant(rng, component)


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


def _classification(rng: random.Random, name: str, cue: Cue) -> str:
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


def _instruction(rng: random.Random, names: list[str]) -> str:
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


def _typo(rng: random.Random, text: str) -> str:
    words = text.split(" ")
    idx = [i for i, w in enumerate(words) if w.strip(".,;:").lower() in _TYPO_WORDS]
    if not idx:
        return text
    i = rng.choice(idx)
    w = words[i]
    core = w.rstrip(".,;:")
    tail = w[len(core):]
    if len(core) < 5:
        return text
    j = rng.randrange(1, len(core) - 2)
    if rng.random() < 0.5:
        core = core[:j] + core[j + 1] + core[j] + core[j + 2:]
    else:
        core = core[:j] + core[j + 1:]
    words[i] = core + tail
    return " ".join(words)


def _describe(rng: random.Random, scene: Scene, instructed: list[str]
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
    described = _describe(rng, scene, instructed)
    assert described is not None  # an id cue always exists
    named = list(instructed)
    style = rng.random()
    sentences: list[str] = []
    listing = _listing(rng, scene, instructed)
    if listing is not None and style < 0.1:
        # "From left to right: the small gear, the big pin, ..."
        text_, side, order, quotes = listing
        short = [short_name(rng, c, named) for c in instructed]
        text = text_ + " " + _instruction(rng, short) + "."
        where = tuple((c, _ranked_canon(side, k, len(order))) for k, c in enumerate(order, 1))
        noisy = _noise(rng, text, typo_rate)
        return Request([noisy], [(c, scene.id_of(c)) for c in instructed], where=where,
                       said=_verbatim(text, noisy, _names_at(text, short, len(text_))),
                       quotes=_verbatim(text, noisy, _quotes_at(text, quotes)))
    if style > 0.88 and len(instructed) >= 2:
        # a dialogue: the first message leaves one part unplaced, the answer places it
        referenced = {r for _, q in described for r in q.refs}
        free = [(c, q) for c, q in described if not q.relational and c not in referenced]
        if free:
            held_comp, held_cue = rng.choice(free)
            rest = [(c, q) for c, q in described if c != held_comp]
            sents = [_classification(rng, name_variant(rng, c), q) for c, q in rest]
            cls = ". ".join(sents)
            # the held part is named in full: its short name would have nothing to stand for
            short = [name_variant(rng, c) if c == held_comp or rng.random() < 0.5
                     else short_name(rng, c, named)
                     for c in instructed]
            first = (cls + ". " if cls else "") + _instruction(rng, short) + "."
            held = (_cap(held_cue.np) if rng.random() < 0.4 and not held_cue.relational
                    else _classification(rng, name_variant(rng, held_comp), held_cue))
            answer = held + "."
            where = tuple((c, q.canon) for c, q in [*rest, (held_comp, held_cue)])
            noisy = _noise(rng, first, typo_rate)
            return Request([noisy, answer], [(c, scene.id_of(c)) for c in instructed],
                           where=where,
                           said=_verbatim(first, noisy, _names_at(first, short, len(cls))),
                           quotes=(*_verbatim(first, noisy, _quotes_at(first, sents)), held))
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
            sentences.append(_classification(rng, name_variant(rng, comp), cue))
        quotes = list(sentences)
        short = [short_name(rng, c, named) if rng.random() < 0.5 else name_variant(rng, c)
                 for c in instructed]
        instr = _instruction(rng, short)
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
    noisy = _noise(rng, text, typo_rate)
    begin = text.find(instr)
    return Request([noisy], [(c, scene.id_of(c)) for c in instructed], where=where,
                   said=_verbatim(text, noisy, _names_at(text, said, begin)),
                   quotes=_verbatim(text, noisy, _quotes_at(text, quotes)))


def _quotes_at(text: str, quotes: list[str]) -> list[tuple[int, int]]:
    """Where each quote (a clause of ``text``) lies in ``text``."""
    spans = []
    for q in quotes:
        a = text.find(q)
        assert a >= 0, (q, text)
        spans.append((a, a + len(q)))
    return spans


def _names_at(text: str, names: list[str] | tuple[str, ...], begin: int) -> list[tuple[int, int]]:
    """Where the instruction (from ``begin``) names each part: in turn, else anywhere after."""
    spans, at = [], begin
    for name in names:
        a = text.find(name, at)
        if a < 0:  # "Assemble B after A" names them out of order
            a = text.find(name, begin)
        assert a >= 0, (name, text)
        spans.append((a, a + len(name)))
        at = a + len(name)
    return spans


def _verbatim(clean: str, noisy: str, spans: list[tuple[int, int]]) -> tuple[str, ...]:
    """The text of ``clean``'s ``spans`` in ``noisy`` (what :func:`_noise` made of ``clean``: the
    same length after a swap or a case change, one character shorter after a deletion)."""
    p = next((k for k, (a, b) in enumerate(zip(clean.lower(), noisy.lower(), strict=False))
              if a != b), len(noisy))
    cut = len(clean) - len(noisy)  # 1 after a deletion at p

    def at(x: int) -> int:
        return x - cut if x > p else x

    return tuple(noisy[at(a):at(b)] for a, b in spans)


def _noise(rng: random.Random, text: str, typo_rate: float) -> str:
    if rng.random() < typo_rate:
        text = _typo(rng, text)
    if rng.random() < 0.15:
        text = text.lower()
    return text


def _listing(rng: random.Random, scene: Scene, instructed: list[str]
             ) -> tuple[str, str, list[str], list[str]] | None:
    """ "From left to right: A, B, C." when every part is clearly apart along that axis."""
    if len(instructed) != len(scene.detections.detections) or len(instructed) < 2:
        return None
    side = rng.choice(["left", "top"])
    key = (lambda c: _pix(scene, c)[0]) if side == "left" else (lambda c: _pix(scene, c)[1])
    order = sorted(instructed, key=key)
    if any(key(b) - key(a) <= STRICT_PX for a, b in itertools.pairwise(order)):
        return None
    words = ("From left to right" if side == "left" else "From top to bottom")
    names = [f"the {name_variant(rng, c)}" for c in order]
    return f"{words}: {', '.join(names[:-1])} and {names[-1]}.", side, order, names


def impossible(scene: Scene, rng: random.Random, kind: str, catalog: Catalog
               ) -> tuple[Scene, Request]:
    """A request for (a variant of) ``scene`` that must be answered with a question."""
    instructed = list(scene.order)
    ids = {c: scene.id_of(c) for c in instructed}

    def id_cues(names: list[str]) -> list[str]:
        return [f"Part {ids[c]} is the {name_variant(rng, c)}." for c in names]

    if kind == "unknown_part":
        bogus = rng.choice(["hex bolt", "spring", "washer", "triangular pin", "hex nut",
                            "huge gear", "bearing", "screw"])
        names = [name_variant(rng, c) for c in instructed]
        pos = rng.randrange(len(names) + 1)
        cls = id_cues(instructed)
        if rng.random() < 0.5:
            cls.append(f"The {bogus} is next to it.")
        names.insert(pos, bogus)
        return scene, Request([" ".join(cls) + " " + _instruction(rng, names) + "."], None, kind)
    if kind == "no_instruction":
        described = _describe(rng, scene, instructed) or []
        text = ". ".join(_classification(rng, name_variant(rng, c), q) for c, q in described)
        return scene, Request([text + "."], None, kind)
    if kind == "contradiction":
        a = rng.choice(instructed)
        others = [c for c in catalog.names() if c not in instructed]
        if rng.random() < 0.5 and len(instructed) >= 2:
            b = rng.choice([c for c in instructed if c != a])
            text = (f"Part {ids[a]} is the {a}. Part {ids[b]} is the {a}. "
                    + " ".join(id_cues([c for c in instructed if c not in (a, b)]))
                    + f" {_instruction(rng, instructed)}.")
        else:
            b = rng.choice(others)
            text = (" ".join(id_cues(instructed)) + f" Part {ids[a]} is also the {b}. "
                    + f"{_instruction(rng, instructed)}.")
        return scene, Request([text], None, kind)
    if kind == "ambiguous_reference":
        # two parts of one category named, the instruction uses the bare category
        gears = [c for c in catalog.names() if c.endswith("gear")]
        pair = rng.sample(gears, 2)
        rest = [c for c in scene.order if not c.endswith("gear")][: max(0, len(scene.order) - 2)]
        sc = _rebuild(scene, pair + rest, catalog, rng)
        ids2 = {c: sc.id_of(c) for c in sc.order}
        text = " ".join(f"Part {ids2[c]} is the {c}." for c in sc.order)
        text += f" Assemble the gear first, then the {pair[1]}."
        return sc, Request([text], None, kind)
    if kind == "ambiguous_location":
        # two parts level on the left; "the leftmost one" cannot tell them apart
        placed = [(c, *_pix(scene, c)) for c in scene.order]
        placed.sort(key=lambda x: x[1])
        c0, u0, v0 = placed[0]
        c1, _u1, v1 = placed[1]
        v1 = v0 + (120 if v0 < 300 else -120)
        placed[1] = (c1, u0 + rng.uniform(-5, 5), v1)
        sc = build_scene(placed, catalog, order=scene.order,
                         ids=[scene.id_of(c) for c, _, _ in placed])
        target = rng.choice([c0, c1])
        rest = [c for c in sc.order if c != target]
        text = (f"The leftmost one is the {name_variant(rng, target)}. "
                + " ".join(f"Part {sc.id_of(c)} is the {c}." for c in rest)
                + f" {_instruction(rng, list(sc.order))}.")
        return sc, Request([text], None, kind)
    if kind == "no_match":
        n = len(scene.detections.detections)
        pts = spatial.points_of(scene.detections)
        top = min(pts, key=lambda p: p.v)
        top_name = scene.truth[top.id]
        other = rng.choice([c for c in instructed if c != top_name] or instructed)
        if rng.random() < 0.5 and other != top_name:
            cue = f"The part above the {top_name} is the {other}."
            rest = [c for c in instructed if c != other]
        else:
            cue = f"Part {n + rng.randint(1, 4)} is the {other}."
            rest = [c for c in instructed if c != other]
        text = " ".join(id_cues(rest)) + f" {cue} {_instruction(rng, instructed)}."
        return scene, Request([text], None, kind)
    if kind == "unnamed_instructed":
        missing = rng.choice(instructed)
        rest = [c for c in instructed if c != missing]
        if not rest:
            extra = rng.choice([c for c in catalog.names() if c not in instructed])
            return scene, Request(
                [" ".join(id_cues(instructed)) + f" {_instruction(rng, [*instructed, extra])}."],
                None, kind)
        return scene, Request([" ".join(id_cues(rest)) + f" {_instruction(rng, instructed)}."],
                              None, kind)
    raise ValueError(f"unknown impossible kind {kind!r}")


def _pix(scene: Scene, component: str) -> tuple[float, float]:
    d = scene.detections.by_id(scene.id_of(component))
    return d.pixel


def _rebuild(scene: Scene, names: list[str], catalog: Catalog, rng: random.Random) -> Scene:
    from covillm.synth.scenes import random_scene

    return random_scene(rng, len(names), catalog, components=names)
