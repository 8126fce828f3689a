"""Object extraction: contours, area and aspect gates, centroids, object depth."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import d435_640x480
from covillm.perception.extract import (
    area_scale,
    contour_mask,
    extract_objects,
    median,
    percentile95,
)
from covillm.perception.surface import fit_surface
from tests.perception.synth import Part, make_scene

INTR = d435_640x480()
SHAPE = (INTR.height, INTR.width)
ROI = (0, 0, INTR.width, INTR.height)


def _extract(depth: np.ndarray, intr=INTR, **kw):
    s = LocalizationSettings(surface="mode", morph_open_px=0, **kw)
    valid = depth > 0
    height = 0.40 - depth
    mask = np.where(valid & (height > s.h_m), 255, 0).astype(np.uint8)
    roi = (0, 0, intr.width, intr.height)
    return extract_objects(mask, depth, valid, height, intr, s, roi)


def test_area_gates_hold_for_640x480_and_scale_with_the_focal_length() -> None:
    depth = np.full(SHAPE, 0.40)
    depth[100:105, 100:105] = 0.35  # 5x5 px, contour area 16: below A_min = 30
    depth[200:207, 200:207] = 0.35  # 7x7 px, contour area 36: kept
    found = _extract(depth)
    assert [r.bbox for r in found] == [(200, 200, 7, 7)]
    big = INTR.scaled(1280, 960)
    assert area_scale(big, LocalizationSettings()) == pytest.approx(4.0)
    depth2 = np.full((960, 1280), 0.40)
    depth2[200:210, 200:210] = 0.35  # the 5x5 object at twice the focal length: 81 < 120
    depth2[400:414, 400:414] = 0.35  # the 7x7 one: 169 ≥ 120
    assert [r.bbox for r in _extract(depth2, big)] == [(400, 400, 14, 14)]
    assert _extract(depth, area_max_px=35.0) == []


def test_aspect_gate_rejects_long_thin_regions() -> None:
    depth = np.full(SHAPE, 0.40)
    depth[100:104, 100:160] = 0.35  # α = 15
    depth[300:320, 300:340] = 0.35  # α = 2
    found = _extract(depth)
    assert [r.bbox[2:] for r in found] == [(40, 20)]
    assert len(_extract(depth, aspect_max=20.0)) == 2


def test_contour_centroid_and_median_depth_are_the_papers() -> None:
    depth = np.full(SHAPE, 0.40)
    yy, xx = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
    blob = ((xx - 250.3) / 20) ** 2 + ((yy - 180.7) / 12) ** 2 <= 1
    depth[blob] = 0.36
    depth[175:185, 245:255] = 0.35
    [r] = _extract(depth, centroid="contour")
    m = cv2.moments(r.contour.reshape(-1, 1, 2))
    assert r.pixel == pytest.approx((m["m10"] / m["m00"], m["m01"] / m["m00"]))
    assert r.pixel == pytest.approx((250.3, 180.7), abs=0.3)
    inside = contour_mask(r.contour, SHAPE)
    assert r.depth_m == pytest.approx(float(np.median(depth[inside])))
    assert r.area_px == pytest.approx(cv2.contourArea(r.contour.reshape(-1, 1, 2)))


def test_holes_inside_a_part_do_not_enter_its_depth() -> None:
    depth = np.full(SHAPE, 0.40)
    depth[100:140, 100:140] = 0.36
    depth[110:130, 110:130:2] = 0.0  # dropouts inside the part
    [r] = _extract(depth, centroid="contour")
    assert r.depth_m == pytest.approx(0.36)


def test_top_face_centroid_is_unbiased_where_the_contour_is_not() -> None:
    pin = Part("round 16", "round", (0.016,), (0.56, -0.12))  # ~200 mm off the optical axis
    scene = make_scene([pin], noise=False, holes=False)
    s_top = LocalizationSettings()
    depth = scene.frame.depth_m
    valid = depth > 0
    surface = fit_surface(depth, valid, INTR, s_top)
    height = surface.height_m(depth, INTR)
    mask = np.where(valid & (height > s_top.h_m), 255, 0).astype(np.uint8)
    truth = scene.truth_pixels[0]
    [top] = extract_objects(mask, depth, valid, height, INTR, s_top, ROI)
    s_paper = LocalizationSettings(centroid="contour")
    [paper] = extract_objects(mask, depth, valid, height, INTR, s_paper, ROI)
    assert np.hypot(*(np.array(top.pixel) - truth)) < 0.7
    assert np.hypot(*(np.array(paper.pixel) - truth)) > 3.0  # the side pulls it inward
    assert top.depth_m == pytest.approx(0.35, abs=0.001)  # the top face, 50 mm above the table
    assert top.height_m == pytest.approx(0.050, abs=0.002)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_percentile_and_median_are_numpys_bit_for_bit(dtype) -> None:
    rng = np.random.default_rng(0)
    for n in [1, 2, 3, 19, 20, 21, 257, 1000, 4001]:
        for values in (rng.normal(0.03, 0.01, n), np.round(rng.normal(0.4, 0.01, n), 3)):
            v = values.astype(dtype)
            p, m = percentile95(v.copy()), median(v.copy())
            assert p == np.percentile(v, 95) and type(p) is type(np.percentile(v, 95))
            assert m == np.median(v)


def test_the_median_depth_on_raw_values_is_the_median_of_the_metres_bit_for_bit() -> None:
    from covillm.perception.extract import median, median_depth
    from covillm.perception.mask import metres

    rng = np.random.default_rng(0)
    for n in (1, 2, 3, 10, 51, 200, 401):
        raw = rng.integers(2900, 3100, n).astype(np.uint16)
        for scale in (1e-4, 1e-3, 0.0010000000474974513):
            assert median_depth(raw, scale) == float(median(metres(raw, scale)))
