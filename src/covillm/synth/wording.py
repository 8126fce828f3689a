"""Building a family's words piece by piece (:mod:`covillm.synth.families`): spans of quotes and
names recorded as the text grows, so typos, fillers and lower case keep them verbatim; places
checked against the localization list; instructions in template or paraphrase form.
"""

from __future__ import annotations

import random
from collections.abc import Sequence
from dataclasses import dataclass, field

from covillm.grounding import spatial
from covillm.synth import phrasing as ph
from covillm.synth.names import name_variant
from covillm.synth.noise import typo
from covillm.synth.scenes import Scene

FILLERS = ("um, ", "uh, ", "so ", "okay so ", "alright, ", "um so ", "well, ")


@dataclass
class Words:
    """Text built piece by piece, with the spans of each part's quote and each step's name."""

    text: str = ""
    quotes: dict[str, tuple[int, int]] = field(default_factory=dict)
    said: dict[str, tuple[int, int]] = field(default_factory=dict)
    rng: random.Random = field(default_factory=random.Random)
    typo_rate: float = 0.0

    def add(self, piece: str, said_for: str | None = None) -> None:
        if self.typo_rate and self.rng.random() < self.typo_rate:
            piece = typo(self.rng, piece)
        a = len(self.text)
        self.text += piece
        if said_for is not None:
            self.said[said_for] = (a, len(self.text))

    def quote(self, component: str, begin: int) -> None:
        self.quotes[component] = (begin, len(self.text))


@dataclass(frozen=True)
class Place:
    """A clearly true description of one part: noun phrase, predicate, canonical phrase."""

    np: str
    pred: str
    canon: str


def points(scene: Scene) -> tuple[list[spatial.Point], dict[int, spatial.Point]]:
    pts = spatial.points_of(scene.detections)
    return pts, {p.id: p for p in pts}


def listed(scene: Scene, i: int, canon: str) -> bool:
    """Whether the localization list gives detection ``i`` the phrase ``canon``."""
    pts, _ = points(scene)
    return canon == f"id {i}" or canon in spatial.singled_out(pts).get(i, ())


def finish(scene: Scene, words: Words, order: Sequence[str], described: Sequence[str],
            canon: dict[str, str], lower: bool, family: str) -> ph.Request:
    """The request: the steps in ``order``; the trace (places in the order ``described``) only
    when every part has a listed place and a quote."""
    text = words.text.lower() if lower else words.text
    expected = [(c, scene.id_of(c)) for c in order]
    trace = all(c in canon and c in words.quotes and listed(scene, scene.id_of(c), canon[c])
                for c in described) and set(described) == set(order)
    said = tuple(text[a:b] for a, b in (words.said[c] for c in order)) \
        if all(c in words.said for c in order) else ()
    if not trace:
        return ph.Request([text], expected, family=family, said=said)
    return ph.Request([text], expected, family=family, said=said,
                      where=tuple((c, canon[c]) for c in described),
                      quotes=tuple(text[a:b] for a, b in (words.quotes[c] for c in described)))


def instruction(words: Words, rng: random.Random, names: dict[str, str], order: Sequence[str],
                 paraphrase: bool) -> None:
    """An instruction naming ``order`` (each name's span recorded) in a template or a
    paraphrase ("I'd like X done first, after that Y, and Z at the end")."""
    n = len(order)
    if not paraphrase:
        forms = [("Assemble ", " first", ", then ", ""), ("Put in ", "", ", then ", ""),
                 ("Start with ", "", ", followed by ", "")]
    else:
        forms = [("I'd like ", " done first", ", after that ", " at the end"),
                 ("Let's go ", "", ", then ", " and that's it"),
                 ("Begin with ", "", ". Next up: ", ". That's the order"),
                 ("", " goes in first", ", after it ", " comes last")]
    head, first_tail, sep, tail = rng.choice(forms)
    words.add(head)
    for k, c in enumerate(order):
        if k:
            words.add(sep)
        words.add("the ")
        words.add(names[c], said_for=c)
        if k == 0:
            words.add(first_tail if n > 1 else "")
    words.add(tail + ".")


def absolute(scene: Scene, comp: str, rng: random.Random, families: Sequence[str] | None = None
              ) -> Place | None:
    """One non-relational cue of the templates' (optionally of ``families`` only)."""
    cues = [c for c in ph._cues(scene, scene.id_of(comp), {}, rng, list(scene.order))
            if not c.relational and (families is None or c.family in families)]
    if not cues:
        return None
    cue = rng.choice(cues)
    return Place(cue.np, cue.pred, cue.canon)


def names_for(scene: Scene, rng: random.Random) -> dict[str, str]:
    """A name variant per part ("mid-size round peg")."""
    return {c: name_variant(rng, c) for c in scene.order}


def describe_each(scene: Scene, rng: random.Random, places: dict[str, Place], order: list[str],
                   typo: float, paraphrase: bool, lower: bool, family: str,
                   filler: float = 0.0) -> ph.Request:
    """"<np> is the <name>." per part, then the instruction (or the instruction first)."""
    names = names_for(scene, rng)
    w = Words(rng=rng, typo_rate=typo)
    described = list(places)
    rng.shuffle(described)

    def classify() -> None:
        for c in described:
            if rng.random() < filler:
                w.add(rng.choice(FILLERS))
            begin = len(w.text)
            p = places[c]
            if paraphrase and rng.random() < 0.5:
                w.add(rng.choice([f"{p.np}? that's the ", f"{ph._cap(p.np)} would be the "]))
                w.add(names[c])
            else:
                w.add(f"{ph._cap(p.np)} is the ")
                w.add(names[c])
            w.quote(c, begin)
            w.add(". ")

    first = rng.random() < 0.7
    if first:
        classify()
    instruction(w, rng, names, order, paraphrase)
    if not first:
        w.add(" ")
        classify()
    w.text = w.text.strip()
    return finish(scene, w, order, described, {c: p.canon for c, p in places.items()}, lower,
                   family)


