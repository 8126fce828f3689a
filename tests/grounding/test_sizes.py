"""Words that contradict the layout by size: the pinhole area check."""

from __future__ import annotations

import pytest

from covillm.grounding import sizes
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

SC = scene((1, "big gear", 150, 150), (2, "small rectangular pin", 450, 120),
           (3, "medium rectangular pin", 330, 380))


def test_a_built_scene_shows_each_part_at_its_catalog_size() -> None:
    for det in SC.detections.detections:
        ratio = sizes.size_ratio(det, CATALOG.get(SC.truth[det.id]), SC.detections)
        assert ratio == pytest.approx(1.0, rel=0.05)


def test_a_gear_named_as_a_small_pin_is_a_contradiction() -> None:
    g = run(SC, "The biggest part is the small rectangular pin. Assemble it.")
    assert not g.ok and g.code == "contradiction" and "does not fit" in (g.question or "")
    # the same words where they fit the layout make a plan
    assert steps(SC, "The biggest part is the big gear. Assemble it.") == [("big gear", 1)]


def test_no_area_no_check() -> None:
    det = SC.detections.detections[0].model_copy(update={"area_px": 0.0})
    assert sizes.size_ratio(det, CATALOG.get("small gear"), SC.detections) is None
    faces = [sizes.face_area_m2(p) for p in CATALOG.parts]
    assert sizes.fits(det, CATALOG.get("small gear"), SC.detections, faces)
