"""Generated requests that must be answered with a question (seeded, reproducible).

:func:`impossible` builds, for (a variant of) a scene, one of :data:`IMPOSSIBLE_KINDS`: an unknown
part, no instruction, a contradiction, an ambiguous name or location, a cue that points at
nothing, an instructed part never located. The words come from :mod:`covillm.synth.phrasing`.
"""

from __future__ import annotations

import random

from covillm.catalog import Catalog
from covillm.grounding import spatial
from covillm.synth.names import name_variant
from covillm.synth.phrasing import (
    Request,
    classification,
    describe,
    instruction,
    pixel_of,
)
from covillm.synth.scenes import Scene, build_scene, random_scene

IMPOSSIBLE_KINDS = ("unknown_part", "no_instruction", "contradiction", "ambiguous_reference",
                    "ambiguous_location", "no_match", "unnamed_instructed")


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
        return scene, Request([" ".join(cls) + " " + instruction(rng, names) + "."], None, kind)
    if kind == "no_instruction":
        described = describe(rng, scene, instructed) or []
        text = ". ".join(classification(rng, name_variant(rng, c), q) for c, q in described)
        return scene, Request([text + "."], None, kind)
    if kind == "contradiction":
        a = rng.choice(instructed)
        others = [c for c in catalog.names() if c not in instructed]
        if rng.random() < 0.5 and len(instructed) >= 2:
            b = rng.choice([c for c in instructed if c != a])
            text = (f"Part {ids[a]} is the {a}. Part {ids[b]} is the {a}. "
                    + " ".join(id_cues([c for c in instructed if c not in (a, b)]))
                    + f" {instruction(rng, instructed)}.")
        else:
            b = rng.choice(others)
            text = (" ".join(id_cues(instructed)) + f" Part {ids[a]} is also the {b}. "
                    + f"{instruction(rng, instructed)}.")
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
        placed = [(c, *pixel_of(scene, c)) for c in scene.order]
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
                + f" {instruction(rng, list(sc.order))}.")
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
        text = " ".join(id_cues(rest)) + f" {cue} {instruction(rng, instructed)}."
        return scene, Request([text], None, kind)
    if kind == "unnamed_instructed":
        missing = rng.choice(instructed)
        rest = [c for c in instructed if c != missing]
        if not rest:
            extra = rng.choice([c for c in catalog.names() if c not in instructed])
            return scene, Request(
                [" ".join(id_cues(instructed)) + f" {instruction(rng, [*instructed, extra])}."],
                None, kind)
        return scene, Request([" ".join(id_cues(rest)) + f" {instruction(rng, instructed)}."],
                              None, kind)
    raise ValueError(f"unknown impossible kind {kind!r}")


def _rebuild(scene: Scene, names: list[str], catalog: Catalog, rng: random.Random) -> Scene:
    return random_scene(rng, len(names), catalog, components=names)
