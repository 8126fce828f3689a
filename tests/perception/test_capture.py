"""capture(): a burst through one filter chain, kept as a DepthFrame."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from covillm.camera.base import CameraError, DepthFrame
from covillm.camera.software import SoftwareDepthCamera
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import T_from_xyz_rpy
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain

INTR = Intrinsics(
    width=160, height=120, fx=96.0, fy=96.0, ppx=80.0, ppy=60.0, depth_scale=0.0005
)


def _scene(rng: np.random.Generator) -> np.ndarray:
    z = np.full((120, 160), 800.0)
    z[30:60, 30:70] = 760.0
    return np.clip(z + rng.normal(0, 4, z.shape), 1, None).astype(np.uint16)


def test_capture_reads_the_burst_and_keeps_the_last_filtered_frame() -> None:
    rng = np.random.default_rng(0)
    images = [_scene(rng) for _ in range(10)]
    T = T_from_xyz_rpy([0.3, 0.0, 0.4], [np.pi, 0.0, 0.0])
    chain = FilterChain.from_settings()
    camera = SoftwareDepthCamera(INTR, images)
    with camera as cam:
        frame = capture(cam, chain, burst=6, T_base_flange=T)
    assert camera.frames_read == 6
    assert isinstance(frame, DepthFrame)
    assert frame.depth.dtype == np.uint16 and frame.depth.shape == (120, 160)
    assert frame.frame_number == 6
    assert frame.timestamp_s == pytest.approx(6 / 30)
    assert frame.intrinsics.depth_scale == 0.0005
    assert frame.T_base_flange is not None and np.array_equal(frame.T_base_flange, T)
    assert frame.depth_m[5:25, 100:150].std() < 0.5 * images[5][5:25, 100:150].std() * 0.0005
    assert np.median(frame.depth_m[35:55, 35:65]) == pytest.approx(0.380, abs=0.001)


def test_capture_copies_and_resets_history() -> None:
    rng = np.random.default_rng(1)
    images = [_scene(rng) for _ in range(4)]
    chain = FilterChain.from_settings()
    with SoftwareDepthCamera(INTR, itertools.cycle(images)) as cam:
        a = capture(cam, chain, burst=4)
        b = capture(cam, chain, burst=4)
        c = capture(cam, chain, burst=4, reset=False)
    assert np.array_equal(a.depth, b.depth)
    assert not np.array_equal(a.depth, c.depth)
    assert a.depth.flags.owndata
    assert a.T_base_flange is None


def test_frames_that_stop_arriving_name_the_count() -> None:
    rng = np.random.default_rng(2)
    camera = SoftwareDepthCamera(INTR, [_scene(rng) for _ in range(3)])
    with camera as cam, pytest.raises(CameraError, match=r"only 3 of 8 burst frames arrived"):
        capture(cam, FilterChain.from_settings(), burst=8)


def test_all_zero_frame_and_bad_arguments() -> None:
    zeros = itertools.repeat(np.zeros((120, 160), np.uint16))
    chain = FilterChain.from_settings()
    with SoftwareDepthCamera(INTR, zeros) as cam:
        with pytest.raises(CameraError, match="no depth"):
            capture(cam, chain, burst=2)
        with pytest.raises(CameraError, match="at least 1"):
            capture(cam, chain, burst=0)
        with pytest.raises(InputError, match="T_base_flange"):
            capture(cam, chain, burst=1, T_base_flange=np.ones((4, 4)))
