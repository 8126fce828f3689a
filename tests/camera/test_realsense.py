"""RealSenseCamera: the live D435 path (this machine has no device, so the error path is real)."""

from __future__ import annotations

import pytest

from covillm.camera import realsense
from covillm.camera.base import CameraError
from covillm.camera.realsense import RealSenseCamera, _override, connected_serials
from covillm.config import CameraSettings
from covillm.geometry.intrinsics import Intrinsics, d435_640x480


def test_no_device_is_a_clear_camera_error() -> None:
    if connected_serials():
        pytest.skip("a RealSense device is connected")
    camera = RealSenseCamera()
    with pytest.raises(CameraError, match="no RealSense device connected"):
        camera.start()
    with pytest.raises(CameraError, match="not started"):
        camera.read()
    with pytest.raises(CameraError, match="intrinsics are read at start"):
        _ = camera.intrinsics
    camera.stop()


def test_unknown_serial_names_the_connected_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(realsense, "connected_serials", lambda: ["123456789012"])
    camera = RealSenseCamera(CameraSettings(serial="000000000000"))
    with pytest.raises(CameraError, match=r"000000000000 not connected \(connected: 123456789012"):
        camera.start()


def test_intrinsics_override_keeps_device_depth_units() -> None:
    device = d435_640x480().model_copy(update={"depth_scale": 0.0001})
    override = Intrinsics(width=640, height=480, fx=390.0, fy=389.0, ppx=321.0, ppy=239.0)
    got = _override(device, override)
    assert (got.fx, got.fy, got.ppx, got.ppy) == (390.0, 389.0, 321.0, 239.0)
    assert got.depth_scale == 0.0001
    assert _override(device, None) is device
    with pytest.raises(CameraError, match="are for 320x240 but the stream is 640x480"):
        _override(device, override.scaled(320, 240))
