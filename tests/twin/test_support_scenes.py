"""Twin scenes with a platform, a tray, or parts staged touching."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.catalog import load_catalog
from covillm.config import CellConfig
from covillm.twin.supports import support_scene


@pytest.mark.parametrize("seed", range(5))
def test_platform_draws_stay_in_range(seed: int) -> None:
    sc = support_scene("platform", seed)
    assert sc.support is not None
    assert 0.020 <= sc.support.height <= 0.080
    assert np.degrees(sc.support.tilt) <= 5.0
    assert 0 < len(sc.on_support) < len(sc.parts)
    for name, (pos, _) in zip(sc.parts, sc.poses, strict=True):
        if name in sc.on_support:  # on the platform's top
            assert pos[2] > 0.015


def test_tray_walls_in_range_and_parts_inside() -> None:
    sc = support_scene("tray", 3)
    assert sc.support is not None and 0.015 <= sc.support.height <= 0.030
    cx, cy = sc.support.center
    sx, sy = sc.support.size
    for name, (pos, _) in zip(sc.parts, sc.poses, strict=True):
        inside = abs(pos[0] - cx) < sx / 2 and abs(pos[1] - cy) < sy / 2
        assert inside == (name in sc.on_support)


def test_touching_pairs_touch() -> None:
    catalog = load_catalog()
    sc = support_scene("touching", 0)
    assert len(sc.touching) >= 3
    pos = {n: np.array(p[:2]) for n, (p, _) in zip(sc.parts, sc.poses, strict=True)}
    for a, b in sc.touching:
        reach = sum(catalog.get(n).footprint[0] / 2 for n in (a, b))
        assert np.linalg.norm(pos[a] - pos[b]) == pytest.approx(reach, abs=0.001)


def test_platform_scene_compiles_and_parts_rest_on_it() -> None:
    sc = support_scene("platform", 1, parts=["small gear", "big circular pin"])
    scene = sc.build(1, CellConfig())
    for name, (pos, _) in zip(sc.parts, sc.poses, strict=True):
        z = scene.part_pose(name)[2, 3]
        assert z == pytest.approx(pos[2], abs=0.003)


@pytest.mark.parametrize("seed", [5002, 5004])
def test_touching_pairs_still_touch_once_settled(seed: int) -> None:
    """Dev seeds where, dropped from 0.5 mm, the small gear walked 6 mm off its pin and the
    medium gear 3 mm off the big one; resting on the table from the start, every pair is
    upright and its centres stay within the outer radii + 2 mm."""
    catalog = load_catalog()
    sc = support_scene("touching", seed)
    scene = sc.build(seed, CellConfig())
    for a, b in sc.touching:
        Ta, Tb = scene.part_pose(a), scene.part_pose(b)
        assert min(Ta[2, 2], Tb[2, 2]) > np.cos(np.radians(15.0))
        reach = sum(max(catalog.get(n).footprint) / 2 for n in (a, b))
        assert np.hypot(*(Ta[:2, 3] - Tb[:2, 3])) <= reach + 0.002, (a, b)
