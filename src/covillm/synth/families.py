"""Named phrase families beyond :func:`covillm.synth.phrasing.request`'s templates.

Each family words a solvable request for a scene in one style an operator uses, and returns
``None`` when the scene gives it nothing clearly true to say. Every label is computed from the
scene's geometry with the generator's strict margins (:data:`~covillm.synth.phrasing.STRICT_PX`,
twice the grounder's tolerances): the expected steps, and, for the trace, each part's place as a
phrase the localization list gives that detection (checked against
:func:`covillm.grounding.spatial.singled_out`; a request with a part that has no such phrase
carries no trace). Quotes and names are recorded as spans while the text is built, so after
typos, fillers and lower case they are still the words verbatim.

:data:`FAMILIES` names them (``templates`` is the original generator), so a dataset or a bench
can hold one family out: :func:`family_request` draws among the families it is given.
"""

from __future__ import annotations

import itertools
import random
from collections.abc import Callable, Sequence

from covillm.grounding import spatial
from covillm.grounding.language import Ordinal, Region, Side
from covillm.grounding.places import text as place_text
from covillm.synth import phrasing as ph
from covillm.synth.scenes import Scene
from covillm.synth.wording import (
    FILLERS,
    Place,
    Words,
    absolute,
    describe_each,
    finish,
    instruction,
    names_for,
    points,
)

_OPPOSITE = {"left": "right", "right": "left", "top": "bottom", "bottom": "top"}


# -- the families ----------------------------------------------------------------------------
def narrative(scene: Scene, rng: random.Random) -> ph.Request | None:
    """Lower-case speech with fillers, each part named with its place in the instruction:
    "um, so first grab the small gear, it's on the far left, and then uh the big pin ..."."""
    places = {c: absolute(scene, c, rng) for c in scene.order}
    if any(p is None for p in places.values()):
        return None
    names = names_for(scene, rng)
    w = Words(rng=rng, typo_rate=0.3)
    w.add(rng.choice(FILLERS))
    for k, c in enumerate(scene.order):
        p = places[c]
        assert p is not None
        if not k:
            w.add(rng.choice(["first grab ", "start with ", "first take "]))
        else:
            w.add(rng.choice([", and then ", ". then ", ", after that ", ", next "]))
            w.add(rng.choice(["uh ", "um ", "", ""]))
        begin = len(w.text)
        w.add("the ")
        w.add(names[c], said_for=c)
        w.add(rng.choice([f", it's {p.pred}", f", the one {p.pred}", f" which is {p.pred}"]))
        w.quote(c, begin)
    w.add(rng.choice([".", " i think.", ", that's it."]))
    return finish(scene, w, scene.order, scene.order,
                   {c: p.canon for c, p in places.items() if p is not None}, True, "narrative")


def counting(scene: Scene, rng: random.Random) -> ph.Request | None:
    """Counting from a side, the first and "the last one" included: "the last one from the
    left is the big pin" (the rightmost), "counting from the top, the second one"."""
    pts, _ = points(scene)
    n = len(pts)
    places: dict[str, Place] = {}
    for c in scene.order:
        i = scene.id_of(c)
        opts: list[Place] = []
        for side in ("left", "right", "top", "bottom"):
            for k in range(1, n + 1):
                if spatial.ranked(pts, side, k, ph.STRICT_PX) != [i]:
                    continue
                if k == n and n >= 3 and spatial.extreme(pts, _OPPOSITE[side], ph.STRICT_PX) \
                        == [i]:
                    np = rng.choice([f"the last one from the {side}",
                                     f"counting from the {side}, the last one"])
                    opts.append(Place(np, np, ph._EXTREME[_OPPOSITE[side]]))
                elif k == 1 and spatial.extreme(pts, side, ph.STRICT_PX) == [i]:
                    np = f"the first one from the {side}"
                    opts.append(Place(np, np, ph._EXTREME[side]))
                elif 1 < k < n:
                    nth = {2: "second", 3: "third"}.get(k, f"{k}th")
                    np = rng.choice([f"the {nth} one from the {side}",
                                     f"counting from the {side}, the {nth} one"])
                    opts.append(Place(np, np, place_text((Ordinal(k, Side(side)),))))
        if not opts:
            other = absolute(scene, c, rng)
            if other is None:
                return None
            opts = [other]
        places[c] = rng.choice(opts)
    if not any("from the" in p.np for p in places.values()):
        return None
    return describe_each(scene, rng, places, list(scene.order), 0.2, False,
                          rng.random() < 0.3, "counting")


def superlative(scene: Scene, rng: random.Random) -> ph.Request | None:
    """Size and height superlatives: "the biggest part", "the smallest one in the picture",
    "the highest part in the picture" (top), "the lowest one" (bottom)."""
    pts, _ = points(scene)
    if len(pts) < 2:
        return None
    places: dict[str, Place] = {}
    for c in scene.order:
        i = scene.id_of(c)
        opts = []
        if spatial.by_size(pts, True, 1, 0.3) == [i]:
            opts += [Place(x, x, "largest") for x in ("the biggest part", "the largest one",
                                                      "the largest part in the picture")]
        if spatial.by_size(pts, False, 1, 0.3) == [i]:
            opts += [Place(x, x, "smallest") for x in ("the smallest part", "the tiniest one",
                                                       "the smallest one in the picture")]
        if spatial.extreme(pts, "top", ph.STRICT_PX) == [i]:
            opts += [Place(x, x, "top-most") for x in ("the highest part in the picture",
                                                       "the highest one")]
        if spatial.extreme(pts, "bottom", ph.STRICT_PX) == [i]:
            opts += [Place(x, x, "bottom-most") for x in ("the lowest one",
                                                          "the lowest part in the picture")]
        if not opts:
            other = absolute(scene, c, rng, ("id", "extreme", "corner", "ordinal"))
            if other is None:
                return None
            opts = [other]
        places[c] = rng.choice(opts)
    if not any(p.canon in ("largest", "smallest") or "highest" in p.np or "lowest" in p.np
               for p in places.values()):
        return None
    return describe_each(scene, rng, places, list(scene.order), 0.2, False,
                          rng.random() < 0.3, "superlative")


def remaining(scene: Scene, rng: random.Random) -> ph.Request | None:
    """All parts but one placed, the last one by complement: "the remaining one is the X",
    "the other one is the X" (no trace: the list has no phrase for "what is left")."""
    if len(scene.order) < 2:
        return None
    rest = list(scene.order)
    left_over = rng.choice(rest)
    rest.remove(left_over)
    places = {c: absolute(scene, c, rng) for c in rest}
    if any(p is None for p in places.values()):
        return None
    names = names_for(scene, rng)
    w = Words(rng=rng, typo_rate=0.2)
    for c in rest:
        p = places[c]
        assert p is not None
        w.add(f"{ph._cap(p.np)} is the ")
        w.add(names[c])
        w.add(". ")
    w.add(rng.choice(["The remaining one is the ", "The other one is the ",
                      "The last part left is the ", "Whatever is left is the "]))
    w.add(names[left_over])
    w.add(". ")
    instruction(w, rng, names, scene.order, rng.random() < 0.5)
    return finish(scene, w, scene.order, (), {}, rng.random() < 0.3, "remaining")


def front_back(scene: Scene, rng: random.Random) -> ph.Request | None:
    """Front/back/near/far for the bottom/top of the overlay (the operator's side is the
    bottom): "the one at the back", "the part nearest to me", "the back-left one"."""
    pts, by_id = points(scene)
    n = len(pts)
    u_mid = (min(p.u for p in pts) + max(p.u for p in pts)) / 2
    v_mid = (min(p.v for p in pts) + max(p.v for p in pts)) / 2
    words = {"top": ["the one at the back", "the part furthest from me", "the far one",
                     "the backmost part"],
             "bottom": ["the one at the front", "the part nearest to me", "the frontmost one",
                        "the closest one to me"]}
    places: dict[str, Place] = {}
    for c in scene.order:
        i = scene.id_of(c)
        t = by_id[i]
        opts = [Place(x, x, ph._EXTREME[side]) for side in ("top", "bottom")
                if spatial.extreme(pts, side, ph.STRICT_PX) == [i] for x in words[side]]
        for v, fb in (("top", "back"), ("bottom", "front")):
            for h in ("left", "right"):
                if n >= 3 and spatial.anchored(pts, h, v, ph.STRICT_PX) == [i] and \
                        (t.u > u_mid) == (h == "right") and (t.v > v_mid) == (v == "bottom"):
                    x = rng.choice([f"the {fb}-{h} one", f"the one at the {fb} {h}"])
                    opts.append(Place(x, x, place_text((Region(h, v),))))  # type: ignore[arg-type]
        if not opts:
            other = absolute(scene, c, rng, ("id", "ordinal", "size"))
            if other is None or "top" in other.np or "bottom" in other.np:
                other = Place(f"part {i}", f"part {i}", f"id {i}")
            opts = [other]
        places[c] = rng.choice(opts)
    if not any(p.canon.startswith(("top", "bottom")) for p in places.values()):
        return None
    return describe_each(scene, rng, places, list(scene.order), 0.2, rng.random() < 0.5,
                          rng.random() < 0.3, "front_back")


def rows(scene: Scene, rng: random.Random) -> ph.Request | None:
    """Rows that carry their own order: "bottom row first, right to left: the A, the B. then
    the top row, left to right: the C and the D" (the steps follow the rows)."""
    pts, _ = points(scene)
    lines = spatial.lines(pts, "row", ph.STRICT_PX)
    if not 2 <= len(lines) <= 3 or any(
            min(p.v for p in b) - max(p.v for p in a) <= 2 * ph.STRICT_PX
            for a, b in itertools.pairwise(lines)):
        return None
    for row in lines:
        us = sorted(p.u for p in row)
        if any(b - a <= ph.STRICT_PX for a, b in itertools.pairwise(us)):
            return None
    truth = scene.truth
    names = names_for(scene, rng)
    row_names = ["top", "bottom"] if len(lines) == 2 else ["top", "middle", "bottom"]
    seq = list(range(len(lines)))
    if rng.random() < 0.5:
        seq.reverse()
    w = Words(rng=rng, typo_rate=0.2)
    order: list[str] = []
    canon: dict[str, str] = {}
    for k, r in enumerate(seq):
        ltr = rng.random() < 0.5
        row = sorted(lines[r], key=lambda p: p.u, reverse=not ltr)
        direction = "left to right" if ltr else "right to left"
        head = f"{ph._cap(row_names[r])} row first" if not k else f"then the {row_names[r]} row"
        w.add(head + (f", {direction}: " if len(row) > 1 else ": "))
        for j, p in enumerate(row):
            c = truth[p.id]
            if j:
                w.add(" and " if j == len(row) - 1 else ", ")
            begin = len(w.text)
            w.add("the ")
            w.add(names[c], said_for=c)
            w.quote(c, begin)
            order.append(c)
            if len(row) >= 2 and j in (0, len(row) - 1):
                end = "left" if (j == 0) == ltr else "right"
                canon[c] = f"{end} in {row_names[r]} row"
        w.add(". ")
    w.text = w.text.strip()
    return finish(scene, w, order, order, canon, rng.random() < 0.3, "rows")


def _relations(pts: list[spatial.Point], ref: spatial.Point, target: int) -> list[str]:
    out = []
    for rel in ("right", "left", "above", "below"):
        if spatial.relation(pts, ref, rel, ph.STRICT_PX, ph.STRICT_PX) == [target] and \
                ph._clearly_dominant(next(p for p in pts if p.id == target), ref, rel):
            out.append(rel)
    return out


def chain(scene: Scene, rng: random.Random) -> ph.Request | None:
    """Chains of relations, each part placed from the one before: "the leftmost one is the
    gear; right of the gear is the big pin, and the part above that pin is the small pin"."""
    pts, by_id = points(scene)
    comps = list(scene.order)
    for path in rng.sample(list(itertools.permutations(comps)),
                           min(24, len(list(itertools.permutations(comps))))):
        rels = [_relations(pts, by_id[scene.id_of(a)], scene.id_of(b))
                for a, b in itertools.pairwise(path)]
        start = absolute(scene, path[0], rng, ("id", "extreme", "corner"))
        if start is None or not all(rels):
            continue
        names = names_for(scene, rng)
        w = Words(rng=rng, typo_rate=0.2)
        begin = len(w.text)
        w.add(f"{ph._cap(start.np)} is the ")
        w.add(names[path[0]])
        w.quote(path[0], begin)
        canon = {path[0]: start.canon}
        for (a, b), opts in zip(itertools.pairwise(path), rels, strict=True):
            rel = rng.choice(opts)
            word = {"right": "right of", "left": "left of"}.get(rel, rel)
            noun = a.split()[-1]
            ref = rng.choice([f"the {names[a]}", f"that {noun}"])
            w.add(rng.choice([", and ", "; ", ". "]))
            begin = len(w.text)
            w.add(rng.choice([f"{word} {ref} is the ", f"the part {word} {ref} is the "]))
            w.add(names[b])
            w.quote(b, begin)
            canon[b] = f"{word} #{scene.id_of(a)}"
        w.add(". ")
        instruction(w, rng, names, comps, rng.random() < 0.5)
        return finish(scene, w, comps, list(path), canon, rng.random() < 0.3, "chain")
    return None


def paraphrase(scene: Scene, rng: random.Random) -> ph.Request | None:
    """The templates' cues in other words, with fillers and typos: "the leftmost part? that's
    the small gear", "I'd like the gear done first, after that the pin"."""
    places = {c: absolute(scene, c, rng) for c in scene.order}
    if any(p is None for p in places.values()):
        return None
    return describe_each(scene, rng, {c: p for c, p in places.items() if p is not None},
                          list(scene.order), 0.35, True, rng.random() < 0.3, "paraphrase",
                          filler=0.3)


def templates(scene: Scene, rng: random.Random) -> ph.Request | None:
    """The original generator (:func:`covillm.synth.phrasing.request`)."""
    return ph.request(scene, rng)


FAMILIES: dict[str, Callable[[Scene, random.Random], ph.Request | None]] = {
    "templates": templates, "narrative": narrative, "counting": counting,
    "superlative": superlative, "remaining": remaining, "front_back": front_back,
    "rows": rows, "chain": chain, "paraphrase": paraphrase,
}
"""Every phrase family by name."""


def family_names(exclude: Sequence[str] = (), only: Sequence[str] | None = None) -> list[str]:
    """The families to draw from: ``only`` (default: all) less ``exclude``; unknown names are a
    ``ValueError`` that lists the known ones."""
    for name in [*exclude, *(only or ())]:
        if name not in FAMILIES:
            raise ValueError(f"unknown phrase family {name!r}; known: {', '.join(FAMILIES)}")
    names = [f for f in (only or FAMILIES) if f not in exclude]
    if not names:
        raise ValueError("no phrase family left to draw from")
    return names


def family_request(scene: Scene, rng: random.Random, families: Sequence[str]
                   ) -> ph.Request | None:
    """A request for ``scene`` from one of ``families``, drawn uniformly among those that have
    something clearly true to say about it; ``None`` when none has (draw another scene)."""
    todo = list(families)
    rng.shuffle(todo)
    for name in todo:
        req = FAMILIES[name](scene, rng)
        if req is not None:
            return req
    return None
