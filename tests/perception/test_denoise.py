"""The librealsense filter chain (Algorithm 1, step 1) on real SDK frames."""

from __future__ import annotations

import itertools

import numpy as np
import pyrealsense2 as rs
import pytest

from covillm.camera.software import SoftwareDepthCamera
from covillm.config import FilterSettings
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.denoise import (
    DisparityTransform,
    FilterChain,
    HoleFilling,
    SpatialFilter,
    TemporalFilter,
)

INTR = Intrinsics(width=160, height=120, fx=96.0, fy=96.0, ppx=80.0, ppy=60.0)


def _noisy(rng: np.random.Generator, sigma_units: float = 3.0) -> np.ndarray:
    """A flat surface at 400 mm with a 20 mm raised block and Gaussian noise."""
    z = np.full((120, 160), 400.0)
    z[40:80, 60:100] = 380.0
    return np.clip(z + rng.normal(0.0, sigma_units, z.shape), 0, None).astype(np.uint16)


def _data(frame: rs.frame) -> np.ndarray:
    return np.asanyarray(frame.get_data())


def test_chain_from_settings_order_and_options() -> None:
    s = FilterSettings(spatial_alpha=0.6, spatial_delta=8, temporal_persistence=2, hole_filling=1)
    chain = FilterChain.from_settings(s)
    kinds = [type(f) for f in chain.filters]
    assert kinds == [DisparityTransform, SpatialFilter, TemporalFilter, HoleFilling,
                     DisparityTransform]
    spatial = chain.filters[1]
    assert isinstance(spatial, SpatialFilter)
    assert spatial.block.get_option(rs.option.filter_smooth_alpha) == pytest.approx(0.6)
    assert spatial.block.get_option(rs.option.filter_smooth_delta) == pytest.approx(8)
    temporal = chain.filters[2]
    assert isinstance(temporal, TemporalFilter)
    assert temporal.block.get_option(rs.option.holes_fill) == 2
    holes = chain.filters[3]
    assert isinstance(holes, HoleFilling)
    assert holes.block.get_option(rs.option.holes_fill) == 1
    no_disp = FilterChain.from_settings(FilterSettings(disparity=False))
    assert [type(f) for f in no_disp.filters] == [SpatialFilter, TemporalFilter, HoleFilling]


@pytest.mark.parametrize("disparity", [True, False])
def test_burst_reduces_noise_and_keeps_the_step(disparity: bool) -> None:
    rng = np.random.default_rng(0)
    images = [_noisy(rng) for _ in range(8)]
    chain = FilterChain.from_settings(FilterSettings(disparity=disparity))
    with SoftwareDepthCamera(INTR, images) as cam:
        for _ in images:
            out = chain.process(cam.read())
    assert isinstance(out, rs.depth_frame)
    assert out.get_profile().format() == rs.format.z16
    depth = _data(out).astype(float)
    flat_raw = images[-1][5:35, 5:55].astype(float)
    flat_out = depth[5:35, 5:55]
    assert flat_out.std() < 0.6 * flat_raw.std()
    # In Z16 space the SDK's recursive spatial filter is biased by a few units (measured +3 here),
    # one reason Intel recommends filtering in disparity space.
    tol = 1 if disparity else 4
    assert abs(np.median(flat_out) - 400) <= tol
    assert abs(np.median(depth[45:75, 65:95]) - 380) <= tol


def test_hole_filling_mode0_takes_left_neighbour() -> None:
    image = np.tile(np.arange(300, 460, dtype=np.uint16), (120, 1))
    image[50, 70:75] = 0
    with SoftwareDepthCamera(INTR, itertools.repeat(image)) as cam:
        out = _data(HoleFilling(0).process(cam.read()))
    assert np.all(out[50, 70:75] == image[50, 69])
    assert np.array_equal(np.delete(out, 50, axis=0), np.delete(image, 50, axis=0))


def test_temporal_history_lives_in_the_chain_and_resets() -> None:
    rng = np.random.default_rng(3)
    images = [_noisy(rng) for _ in range(4)]
    chain = FilterChain.from_settings()

    def run() -> np.ndarray:
        with SoftwareDepthCamera(INTR, images) as cam:
            return np.array(
                [_data(chain.process(cam.read())).copy() for _ in images], dtype=np.uint16
            )

    first = run()
    continued = run()
    assert not np.array_equal(first[0], continued[0])  # history carried over
    chain.reset()
    again = run()
    assert np.array_equal(first, again)


def test_disparity_pair_round_trips() -> None:
    image = np.full((120, 160), 400, np.uint16)
    with SoftwareDepthCamera(INTR, itertools.repeat(image)) as cam:
        frame = cam.read()
        disparity = DisparityTransform(True).process(frame)
        assert disparity.get_profile().format() == rs.format.disparity32
        back = DisparityTransform(False).process(disparity)
    assert np.array_equal(_data(back), image)
    assert len(FilterChain([DisparityTransform(True), DisparityTransform(False)])) == 2
