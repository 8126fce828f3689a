"""Signatures are measured in metres on the top face and tell the catalog sizes apart."""

from __future__ import annotations

import math

import pytest

from covillm.config import LocalizationSettings
from covillm.memory.match import CORNER_RADIAL
from covillm.memory.signature import signatures
from covillm.memory.store import confidence
from covillm.perception.localize import localize
from tests.perception.scenes_flat import TABLE_M, Canvas


def _disc(r_px: float, top: float, hole_px: float = 0.0, seed: int = 0):
    c = Canvas(seed=seed)
    c.disc((300, 240), r_px, top, hole_px)
    loc = localize(c.frame(), LocalizationSettings())
    assert len(loc.detections) == 1
    return signatures(loc)[1], c.K


def test_a_disc_in_metres() -> None:
    sig, K = _disc(20, 0.02)
    metres_per_px = (TABLE_M - 0.02) / K.fx
    d = 2 * 20 * metres_per_px
    assert sig.length_m == pytest.approx(d, rel=0.06)
    assert sig.width_m == pytest.approx(d, rel=0.06)
    assert sig.area_m2 == pytest.approx(math.pi * (d / 2) ** 2, rel=0.1)
    assert sig.height_m == pytest.approx(0.02, abs=0.002)
    assert sig.circularity > 0.85
    assert sig.aspect == pytest.approx(1.0, abs=0.1)
    assert len(sig.hu) == 7
    assert sig.pixel_m == pytest.approx(metres_per_px, rel=0.02)
    assert sig.pixels_across == pytest.approx(math.sqrt(math.pi) * 20, rel=0.1)
    assert sig.radial < CORNER_RADIAL  # a disc has no corners


def test_a_block_has_corners() -> None:
    c = Canvas(seed=4)
    c.block((280, 220, 300, 236), 0.05)
    loc = localize(c.frame(), LocalizationSettings())
    assert len(loc.detections) == 1
    assert signatures(loc)[1].radial >= CORNER_RADIAL


def test_the_same_part_matches_another_size_does_not() -> None:
    a, _ = _disc(12, 0.02, seed=1)
    b, _ = _disc(12, 0.02, seed=2)
    c, _ = _disc(17, 0.02, seed=3)
    assert confidence(a, b) > 0.5
    assert confidence(a, c) < 0.05
