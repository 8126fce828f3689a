"""A synthetic scene recorded to .db3 and played back localizes exactly as the live stream."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from covillm.camera.base import DepthFrame
from covillm.camera.recording import RecordingCamera, record
from covillm.camera.software import SoftwareDepthCamera
from covillm.config import FilterSettings, LocalizationSettings
from covillm.geometry.intrinsics import d435_640x480
from covillm.geometry.transforms import T_from_xyz_rpy
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain

INTR = d435_640x480()
BLOCKS = [  # u0, v0, width, height (px), top above the table (mm)
    (100, 120, 50, 40, 30),
    (300, 260, 36, 36, 20),
    (470, 100, 70, 30, 45),
]


def scene(n: int, seed: int = 0) -> list[np.ndarray]:
    """A table 400 mm below the camera with raised blocks; 1 mm noise and a few dropouts."""
    rng = np.random.default_rng(seed)
    z = np.full((INTR.height, INTR.width), 400.0)
    for u0, v0, w, h, top in BLOCKS:
        z[v0 : v0 + h, u0 : u0 + w] = 400.0 - top
    frames = []
    for _ in range(n):
        noisy = z + rng.normal(0.0, 1.0, z.shape)
        noisy[rng.random(z.shape) < 0.01] = 0.0
        frames.append(np.round(noisy).astype(np.uint16))
    return frames


def _live(frames: list[np.ndarray], burst: int) -> DepthFrame:
    with SoftwareDepthCamera(INTR, frames) as cam:
        return capture(cam, FilterChain.from_settings(FilterSettings()), burst)


def _played(frames: list[np.ndarray], burst: int, path: Path) -> DepthFrame:
    with SoftwareDepthCamera(INTR, frames) as cam:
        record(cam, path, len(frames))
    with RecordingCamera(path) as cam:
        return capture(cam, FilterChain.from_settings(FilterSettings()), burst)


def test_played_back_frames_filter_bit_exactly_like_live(tmp_path: Path) -> None:
    frames = scene(8)
    live = _live(frames, 8)
    played = _played(frames, 8, tmp_path / "scene.db3")
    assert played.intrinsics == live.intrinsics
    assert played.frame_number == live.frame_number == 8
    assert played.timestamp_s == pytest.approx(live.timestamp_s)
    assert np.array_equal(played.depth, live.depth)
    # and filtering did something: the result is not just the last raw frame
    assert not np.array_equal(live.depth, frames[-1])
    assert (live.depth == 0).sum() < (frames[-1] == 0).sum()


def test_played_back_scene_gives_the_same_detections(tmp_path: Path) -> None:
    loc = pytest.importorskip("covillm.perception.localize")
    frames = scene(8, seed=1)
    T_base_flange = T_from_xyz_rpy([0.4, 0.0, 0.45], [np.pi, 0.0, 0.0])
    live = _live(frames, 8)
    played = _played(frames, 8, tmp_path / "scene.db3")
    live.T_base_flange = played.T_base_flange = T_base_flange
    settings = LocalizationSettings()
    a = loc.localize(live, settings, np.eye(4))
    b = loc.localize(played, settings, np.eye(4))
    loc.save_localization(a, tmp_path / "live")
    loc.save_localization(b, tmp_path / "played")
    text_a = (tmp_path / "live" / "detections.json").read_text()
    assert text_a == (tmp_path / "played" / "detections.json").read_text()
    from covillm.perception.detections import read_detections

    detections = read_detections(tmp_path / "live" / "detections.json").detections
    assert len(detections) == len(BLOCKS)
    centres = sorted((u0 + (w - 1) / 2, v0 + (h - 1) / 2) for u0, v0, w, h, _ in BLOCKS)
    found = sorted(d.pixel for d in detections)
    assert np.allclose(found, centres, atol=2.0)
