"""Synthetic scenes: plausible pixel areas, base positions from the scan pose, no overlaps."""

from __future__ import annotations

import math
import random

import numpy as np

from covillm.geometry.eye2hand import camera_to_base
from covillm.geometry.transforms import as_T
from covillm.synth.scenes import (
    LAYOUTS,
    T_base_flange_scan,
    build_scene,
    product_scene,
    random_scene,
)
from tests.grounding.grounding_helpers import CATALOG


def test_areas_follow_the_pinhole_model() -> None:
    sc = build_scene([("big gear", 320, 240), ("small rectangular pin", 100, 100)], CATALOG)
    big, pin = sc.detections.detections
    # 62 mm gear whose top is 0.38 m away, fx = 384: diameter ≈ 62.7 px
    assert math.isclose(big.area_px, math.pi / 4 * (0.062 * 384 / 0.38) ** 2, rel_tol=1e-3)
    assert pin.bbox_px == (round(0.008 * 384 / 0.35), round(0.007 * 384 / 0.35))
    assert big.area_px > 20 * pin.area_px


def test_base_positions_match_eye2hand() -> None:
    sc = build_scene([("medium gear", 50, 400)], CATALOG)
    d = sc.detections.detections[0]
    intr = sc.detections.frame.intrinsics
    p_cam = intr.deproject([d.pixel], [d.depth_m])[0]
    T = as_T(sc.detections.frame.T_base_flange or np.eye(4).tolist())
    expected = camera_to_base(p_cam, T, np.eye(4))
    assert np.allclose(d.base_m, expected)
    assert math.isclose(d.base_m[2], 0.020, abs_tol=1e-9)  # the gear's top face
    assert np.allclose(T_base_flange_scan()[:3, 2], [0, 0, -1])  # looking down


def test_random_scenes_are_distinct_parts_apart() -> None:
    rng = random.Random(3)
    for layout in LAYOUTS:
        for n in (2, 3, 4):
            sc = random_scene(rng, n, CATALOG, layout=layout)
            px = [d.pixel for d in sc.detections.detections]
            assert len(set(sc.truth.values())) == n
            assert sorted(sc.truth) == list(range(1, n + 1))
            assert all(0 < u < 640 and 0 < v < 480 for u, v in px)
            assert min(math.dist(a, b) for i, a in enumerate(px) for b in px[i + 1:]) >= 70
    sc = product_scene(rng, 3, 2, CATALOG)
    assert sc.order == ("big circular pin", "small gear", "medium rectangular pin",
                        "medium circular pin")
    assert sc.expected_steps()[0] == ("big circular pin", sc.id_of("big circular pin"))
