"""make_camera: one config dataclass per backend."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest

from covillm.camera import (
    CameraError,
    ImageCameraConfig,
    RealSenseCameraConfig,
    RecordingCameraConfig,
    SoftwareDepthCamera,
    make_camera,
    register_camera,
)
from covillm.camera.images import DepthImageCamera
from covillm.camera.realsense import RealSenseCamera
from covillm.camera.recording import RecordingCamera
from covillm.config import CameraSettings
from covillm.geometry.intrinsics import Intrinsics

INTR = Intrinsics(width=32, height=24, fx=20.0, fy=20.0, ppx=16.0, ppy=12.0)


def test_builtin_backends(tmp_path: Path) -> None:
    png = tmp_path / "d.png"
    cv2.imwrite(str(png), np.full((24, 32), 500, np.uint16))
    image_cam = make_camera(ImageCameraConfig(png, INTR))
    assert isinstance(image_cam, DepthImageCamera)
    assert image_cam.intrinsics == INTR
    live = make_camera(RealSenseCameraConfig(CameraSettings(fps=15)))
    assert isinstance(live, RealSenseCamera) and live.settings.fps == 15
    rec = make_camera(RecordingCameraConfig(tmp_path / "r.db3", timeout_s=1.0))
    assert isinstance(rec, RecordingCamera) and rec.timeout_s == 1.0
    assert RealSenseCameraConfig().type == "realsense"


def test_registered_backend_and_unknown_config() -> None:
    @dataclass
    class FlatConfig:
        depth: int

    register_camera(
        FlatConfig,
        lambda c: SoftwareDepthCamera(INTR, lambda: np.full((24, 32), c.depth, np.uint16)),
    )
    with make_camera(FlatConfig(700)) as cam:
        assert np.asanyarray(cam.read().get_data())[0, 0] == 700
    with pytest.raises(CameraError, match=r"no camera backend for int \(known: "):
        make_camera(3)
