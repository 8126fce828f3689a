"""The named phrase families: labels from the scene, verbatim quotes, listed places, and no
family that makes the rules grounder plan wrong; a dataset can hold a family out."""

from __future__ import annotations

import random

import pytest

from covillm.catalog import load_catalog
from covillm.finetune import dataset as ds
from covillm.grounding import spatial
from covillm.grounding.grounder import ground
from covillm.synth.families import FAMILIES, family_names, family_request
from covillm.synth.scenes import random_scene

CAT = load_catalog()


@pytest.mark.parametrize("name", sorted(FAMILIES))
def test_family_words_are_true_of_the_scene(name: str) -> None:
    rng = random.Random(7)
    made = 0
    for _ in range(25):
        scene = random_scene(rng, rng.choice((2, 3, 4)), CAT)
        req = FAMILIES[name](scene, rng)
        if req is None:
            continue
        made += 1
        assert req.family == name and req.expected is not None
        text = " ".join(req.messages)
        # every part, each with its own detection
        assert sorted(req.expected) == sorted((c, scene.id_of(c)) for c in scene.order)
        if name != "rows":  # rows order the steps themselves
            assert [c for c, _ in req.expected] == list(scene.order)
        assert all(s in text for s in req.said) and all(q in text for q in req.quotes)
        places = spatial.singled_out(spatial.points_of(scene.detections))
        for comp, where in req.where:
            i = scene.id_of(comp)
            assert where == f"id {i}" or where in places[i], (text, comp, where)
        got = ground(scene.detections, req.messages, CAT)
        if got.question is None:  # asking is fine; a wrong plan never is
            assert list(got.steps) == req.expected, text
    assert made >= 8


def test_rows_follow_the_rows_and_their_direction() -> None:
    rng = random.Random(3)
    seen = 0
    for _ in range(80):
        scene = random_scene(rng, rng.choice((3, 4)), CAT)
        req = FAMILIES["rows"](scene, rng)
        if req is None or req.expected is None:
            continue
        seen += 1
        vs = [scene.detections.by_id(i).pixel[1] for _, i in req.expected]
        text = req.messages[0].lower()
        if text.startswith("top row first"):
            assert vs[0] < min(vs) + 40  # a part of the top row
        elif text.startswith("bottom row first"):
            assert vs[0] > max(vs) - 40
    assert seen >= 3


def test_families_can_be_held_out() -> None:
    assert family_names() == list(FAMILIES)
    assert "chain" not in family_names(exclude=["chain"])
    assert family_names(only=["rows", "chain"], exclude=["rows"]) == ["chain"]
    with pytest.raises(ValueError, match="unknown phrase family"):
        family_names(exclude=["nope"])
    with pytest.raises(ValueError, match="no phrase family"):
        family_names(only=["rows"], exclude=["rows"])
    rng = random.Random(0)
    scene = random_scene(rng, 3, CAT)
    assert family_request(scene, rng, ["narrative"]).family == "narrative"  # type: ignore[union-attr]
    held = family_names(exclude=["narrative", "templates"])
    examples = ds.build_dataset(24, seed=40, families=held)
    fams = {e.family for e in examples}
    assert not fams & {"narrative", "templates"} and len(fams - {"impossible"}) >= 3
    for e in examples:
        assert e.family == "impossible" or e.expected is not None
