"""Operator phrasing: seeded, varied, and every family shows up."""

from __future__ import annotations

import random

from covillm.grounding.spatial import points_of, singled_out
from covillm.synth import impossible, phrasing
from covillm.synth.scenes import random_scene
from tests.grounding.grounding_helpers import CATALOG


def _texts(seed: int, n: int = 200) -> list[str]:
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        sc = random_scene(rng, rng.choice((2, 3, 4)), CATALOG)
        out.append(phrasing.request(sc, rng).messages[0])
    return out


def test_seeded_and_varied() -> None:
    a, b = _texts(11, 60), _texts(11, 60)
    assert a == b
    assert len(set(a)) == len(a)
    # every phrase kind shows up in a sample of 600 requests (three seeds: which phrases one
    # seed's sample draws moves with any change to the places that single a part out)
    joined = "\n".join(t for seed in (12, 13, 14) for t in _texts(seed)).lower()
    for words in ("part ", "leftmost", "right of", "from the", "corner", "row", "then", "first",
                  "finally", "1.", "->", "largest", "round", "square", "cog", "peg", "little",
                  "large", "middle-sized", "biggest", "next to", "below", "between",
                  "in that order", "before", "after"):
        assert words in joined, words


def test_impossible_requests_expect_a_question() -> None:
    rng = random.Random(5)
    for kind in impossible.IMPOSSIBLE_KINDS:
        sc, req = impossible.impossible(random_scene(rng, 3, CATALOG), rng, kind, CATALOG)
        assert req.expected is None and req.kind == kind and req.messages[0]
        assert set(sc.truth.values()) <= set(CATALOG.names())


def test_each_request_says_where_each_part_is_in_the_lists_words() -> None:
    """``Request.where`` names, per part, a phrase the localization list gives its detection."""
    catalog = CATALOG
    families = set()
    for seed in range(300):
        rng = random.Random(seed)
        scene = random_scene(rng, rng.randint(2, 4), catalog)
        req = phrasing.request(scene, rng)
        assert req.expected is not None
        assert sorted(c for c, _ in req.where) == sorted(c for c, _ in req.expected)
        assert len(req.quotes) == len(req.where) and len(req.said) == len(req.expected)
        # quotes and names are the words as written, typos and case included
        text = " ".join(req.messages)
        assert all(q in text for q in req.quotes), (seed, req.quotes, text)
        assert all(x in text for x in req.said), (seed, req.said, text)
        places = singled_out(points_of(scene.detections))
        for comp, where in req.where:
            i = scene.id_of(comp)
            assert where == f"id {i}" or where in places[i], (seed, comp, where, places[i])
            families.add("id" if where.startswith("id ") else where.split(" #")[0].split()[-1])
    assert {"id", "leftmost", "corner", "row", "largest"} <= families
