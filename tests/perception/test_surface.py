"""Surface models: the paper's histogram mode and the RANSAC table plane (with walls, bowl)."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.config import LocalizationSettings
from covillm.errors import CovillmError
from covillm.geometry.intrinsics import d435_640x480
from covillm.perception.errors import PerceptionError
from covillm.perception.histogram import histogram_mode, histogram_mode_raw
from covillm.perception.planes import Plane, pixel_rays, ray_axes
from covillm.perception.surface import Surface, fit_surface

INTR = d435_640x480()
XN, YN = pixel_rays(INTR)
SHAPE_ = (INTR.height, INTR.width)


def plane_depth(normal, offset: float) -> np.ndarray:
    """Depth of the plane ``n·P + c = 0`` along every pixel ray (``P = (x_n z, y_n z, z)``)."""
    a, b, c = normal
    return -offset / (a * XN + b * YN + c)


def tilted_normal(deg: float) -> np.ndarray:
    t = np.radians(deg)
    return np.array([0.0, np.sin(t), -np.cos(t)])


def noisy(depth: np.ndarray, seed: int = 0, rms: float = 0.0007) -> np.ndarray:
    return depth + np.random.default_rng(seed).normal(0, rms, depth.shape)


def test_histogram_mode_is_the_centre_of_the_fullest_bin() -> None:
    s = LocalizationSettings(bin_width=0.002)
    values = np.r_[np.full(600, 0.4011), np.full(400, 0.45)]
    d_s = histogram_mode(values, s)
    assert abs(d_s - 0.4011) <= 0.001
    assert histogram_mode(np.r_[values, np.full(700, 0.3)], s) == pytest.approx(0.3, abs=0.001)


def test_histogram_mode_of_nothing_is_a_perception_error() -> None:
    with pytest.raises(PerceptionError, match="no valid depth"):
        histogram_mode(np.array([]), LocalizationSettings())
    assert issubclass(PerceptionError, CovillmError)


def test_mode_surface_is_the_papers_threshold() -> None:
    rng = np.random.default_rng(3)
    depth = rng.uniform(0.3, 0.5, size=(48, 64))
    surface = Surface("mode", 0.42)
    h_m = 0.008
    ours = surface.height_m(depth, INTR) > h_m
    paper = depth < 0.42 - h_m
    assert np.array_equal(ours, paper)


def test_plane_fit_recovers_a_tilted_table_under_parts() -> None:
    n = tilted_normal(3.0)
    table = plane_depth(n, 0.40)
    depth = noisy(table)
    depth[100:160, 100:200] -= 0.030  # parts ~30 mm tall on 8 % of the image
    depth[300:380, 400:470] -= 0.050
    valid = np.ones(depth.shape, bool)
    s = LocalizationSettings()
    surface = fit_surface(depth, valid, INTR, s)
    assert surface.kind == "plane" and len(surface.planes) == 1
    normal = np.array(surface.planes[0].normal)
    assert np.degrees(np.arccos(normal @ n)) < 0.1
    assert surface.planes[0].tilt_rad == pytest.approx(np.radians(3.0), abs=0.002)
    h = surface.height_m(depth, INTR)
    free = np.ones(depth.shape, bool)
    free[90:170, 90:210] = free[290:390, 390:480] = False
    assert np.percentile(np.abs(h[free]), 99.5) < 0.003
    assert np.median(h[110:150, 110:190]) == pytest.approx(0.030 * abs(n[2]), abs=0.002)


def test_a_tilted_table_defeats_the_constant_surface_but_not_the_plane() -> None:
    depth = noisy(plane_depth(tilted_normal(3.0), 0.40))
    depth[20:50, 300:330] -= 0.020  # a 20 mm gear on the near side of the table
    depth[430:460, 300:330] -= 0.020  # and one on the far side, ~25 mm deeper
    valid = np.ones(depth.shape, bool)
    mode = fit_surface(depth, valid, INTR, LocalizationSettings(surface="mode"))
    plane = fit_surface(depth, valid, INTR, LocalizationSettings(surface="plane"))
    h_m = LocalizationSettings().h_m
    h_mode, h_plane = mode.height_m(depth, INTR), plane.height_m(depth, INTR)
    assert np.median(h_mode[25:45, 305:325]) > h_m
    assert np.median(h_mode[435:455, 305:325]) < h_m  # the paper's threshold misses it
    assert np.median(h_plane[25:45, 305:325]) == pytest.approx(0.020, abs=0.002)
    assert np.median(h_plane[435:455, 305:325]) == pytest.approx(0.020, abs=0.002)


def _bin_depth() -> np.ndarray:
    """A box floor at 0.45 m with walls rising 40° at the left and right (the nearest plane
    is what the camera sees inside a hollow)."""
    floor = plane_depth((0.0, 0.0, -1.0), 0.45)
    t = np.radians(40.0)
    right = plane_depth((-np.sin(t), 0.0, -np.cos(t)), 0.45 * np.cos(t) + 0.20 * np.sin(t))
    left = plane_depth((np.sin(t), 0.0, -np.cos(t)), 0.45 * np.cos(t) + 0.20 * np.sin(t))
    walls = np.where(right > 0, right, np.inf), np.where(left > 0, left, np.inf)
    return np.minimum(floor, np.minimum(*walls))


def test_bin_walls_are_background_when_wall_planes_are_allowed() -> None:
    clean = _bin_depth()
    depth = noisy(clean)
    depth[220:260, 300:340] -= 0.020  # a part on the floor
    valid = np.ones(depth.shape, bool)
    walls = fit_surface(depth, valid, INTR, LocalizationSettings(plane_max_count=4))
    assert len(walls.planes) == 3
    h = walls.height_m(depth, INTR)
    on_wall = clean < 0.445
    assert on_wall.mean() > 0.15
    assert np.percentile(np.abs(h[on_wall]), 99) < 0.004
    assert np.median(h[225:255, 305:335]) == pytest.approx(0.020, abs=0.002)
    table_only = fit_surface(depth, valid, INTR, LocalizationSettings(plane_max_count=1))
    assert len(table_only.planes) == 1
    assert np.mean(table_only.height_m(depth, INTR)[on_wall] > 0.008) > 0.5


def test_a_large_flat_box_is_never_taken_for_a_wall() -> None:
    depth = noisy(plane_depth(tilted_normal(2.0), 0.40))
    depth[50:300, 50:350] -= 0.030  # a box lying flat: a parallel plane with 30 % support
    valid = np.ones(depth.shape, bool)
    surface = fit_surface(depth, valid, INTR, LocalizationSettings())
    assert len(surface.planes) == 1
    assert np.median(surface.height_m(depth, INTR)[60:290, 60:340]) == pytest.approx(
        0.030, abs=0.002
    )


def test_the_bowl_takes_out_a_slow_bend_of_the_table() -> None:
    bend = 0.02 * XN**2  # ~5 mm at the left and right edges, like the real frames
    depth = noisy(plane_depth(tilted_normal(2.0), 0.45) - bend)
    valid = np.ones(depth.shape, bool)
    with_bowl = fit_surface(depth, valid, INTR, LocalizationSettings(plane_bowl=True))
    without = fit_surface(depth, valid, INTR, LocalizationSettings(plane_bowl=False))
    assert np.percentile(np.abs(with_bowl.height_m(depth, INTR)), 99.5) < 0.003
    assert np.percentile(np.abs(without.height_m(depth, INTR)), 99.5) > 0.003
    assert len(with_bowl.planes[0].bowl) == 6 and not without.planes[0].bowl


def test_too_few_pixels_for_a_plane_is_a_perception_error() -> None:
    depth = np.full((INTR.height, INTR.width), 0.4)
    valid = np.zeros(depth.shape, bool)
    valid[10, 10:12] = True
    with pytest.raises(PerceptionError, match="too few"):
        fit_surface(depth, valid, INTR, LocalizationSettings())


def test_the_same_frame_always_gives_the_same_plane() -> None:
    depth = noisy(plane_depth(tilted_normal(2.5), 0.40), seed=5)
    valid = np.ones(depth.shape, bool)
    a = fit_surface(depth, valid, INTR, LocalizationSettings())
    b = fit_surface(depth, valid, INTR, LocalizationSettings())
    assert a == b


@pytest.mark.parametrize("scale", [0.001, 0.0001, 0.00025])
def test_raw_histogram_is_the_float_histogram_bit_for_bit(scale: float) -> None:
    """Quantized depths sit exactly on bin edges; the raw-count path must bin them as
    np.histogram does (the ROI's valid depths only)."""
    rng = np.random.default_rng(int(scale * 1e5))
    s = LocalizationSettings(d_min=0.2, d_max=0.9, bin_width=0.002)
    for _ in range(40):
        raw = np.round(rng.normal(0.5, 0.2, (60, 80)) / scale).clip(0, 65535).astype(np.uint16)
        raw[rng.random(raw.shape) < 0.3] = raw.flat[0]  # a crowded level decides the mode
        depth = raw.astype(np.float64) * scale
        valid = (depth > s.d_min) & (depth < s.d_max)
        assert histogram_mode_raw(raw, scale, s) == histogram_mode(depth[valid], s)


def test_raw_histogram_without_valid_depth_is_a_perception_error() -> None:
    with pytest.raises(PerceptionError):
        histogram_mode_raw(np.zeros((4, 4), np.uint16), 0.001, LocalizationSettings())


def test_a_given_surface_depth_is_used_as_is() -> None:
    depth = np.full(SHAPE_, 0.40)
    valid = np.ones(SHAPE_, bool)
    s = LocalizationSettings(surface="mode")
    assert fit_surface(depth, valid, INTR, s).depth_m == histogram_mode(depth[valid], s)
    assert fit_surface(depth, valid, INTR, s, d_s=0.5).depth_m == 0.5


def test_row_and_column_rays_are_the_pixel_rays() -> None:
    xn, yn = ray_axes(INTR)
    assert xn.shape == (1, INTR.width) and yn.shape == (INTR.height, 1)
    np.testing.assert_allclose(np.broadcast_to(xn, XN.shape), XN, atol=1e-6)
    np.testing.assert_allclose(np.broadcast_to(yn, YN.shape), YN, atol=1e-6)


def test_float32_plane_height_matches_the_float64_formula() -> None:
    plane = Plane((0.01, 0.2, -0.98), 0.39, 1.0, bowl=(1e-3, 2e-3, -1e-3, 3e-3, 4e-3, -2e-3))
    depth = noisy(np.full(SHAPE_, 0.40))
    a, b, c = plane.normal
    bw = plane.bowl
    want = depth * (a * XN + b * YN + c) + plane.offset - (
        bw[0] + bw[1] * XN + bw[2] * YN + bw[3] * XN**2 + bw[4] * XN * YN + bw[5] * YN**2
    )
    got = Surface("plane", 0.4, (plane,)).height_m(depth, INTR)
    assert got.dtype == np.float32
    np.testing.assert_allclose(got, want, atol=2e-7)


def test_raw_histogram_of_a_large_image_is_the_float_histogram_bit_for_bit() -> None:
    """Images above the bincount size take the counted-bins proof path; same answer."""
    rng = np.random.default_rng(7)
    s = LocalizationSettings()
    for tilt in (0.0, 4.0):  # a level table (one full bin) and a tilted one (several close bins)
        z = noisy(plane_depth(tilted_normal(tilt), 0.40), seed=int(tilt))
        raw = np.round(z / 0.001).astype(np.uint16)
        raw[rng.random(raw.shape) < 0.05] = 0
        depth = raw * 0.001
        valid = (depth > s.d_min) & (depth < s.d_max)
        assert histogram_mode_raw(raw, 0.001, s) == histogram_mode(depth[valid], s)
        total = int(np.count_nonzero(valid))
        assert histogram_mode_raw(raw, 0.001, s, total=total) == histogram_mode(depth[valid], s)


@pytest.mark.parametrize("scale", [0.001, 0.0001])
def test_mode_mask_from_raw_values_is_the_height_threshold(scale: float) -> None:
    raw = np.arange(65536, dtype=np.uint16).reshape(256, 256)
    for d_s in (0.4, 0.4011, 3.2):
        surface = Surface("mode", d_s)
        above = surface.raw_above(raw, scale, 0.008)
        want = surface.height_m(raw, INTR, scale) > 0.008
        assert above is not None and np.array_equal(above > 0, want)
    flat = Surface("plane", 0.4, (Plane((0.0, 0.0, -1.0), 0.4, 1.0),))
    assert flat.raw_above(raw, scale, 0.008) is None


@pytest.mark.parametrize("kind", ["mode", "plane"])
def test_heights_are_nan_exactly_where_the_depth_is_invalid(kind: str) -> None:
    depth = noisy(np.full(SHAPE_, 0.40))
    raw = np.round(depth / INTR.depth_scale).astype(np.uint16)
    valid = np.random.default_rng(2).random(SHAPE_) > 0.1
    plane = Plane((0.01, 0.02, -0.9997), 0.40, 1.0, bowl=(1e-3, 0.0, 0.0, 2e-3, 1e-3, 0.0))
    surface = Surface("mode", 0.40) if kind == "mode" else Surface("plane", 0.40, (plane,))
    plain = surface.height_m(raw, INTR, INTR.depth_scale)
    marked = surface.height_m(raw, INTR, INTR.depth_scale, valid)
    assert np.array_equal(np.isnan(marked), ~valid)
    assert np.array_equal(marked[valid], plain[valid])

