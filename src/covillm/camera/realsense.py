"""A live Intel RealSense D435 (or any D4xx) streaming depth through ``rs.pipeline``.

The stream is Z16 at ``CameraSettings.width x height`` and ``fps`` (the paper: 640x480 at 30 fps).
After :meth:`RealSenseCamera.start` the intrinsics are the device's own (read from the depth
stream profile) and the depth units come from the depth sensor (``get_depth_scale()``, m/unit).
``CameraSettings.intrinsics`` replaces the lens parameters (e.g. after a recalibration); the
depth units always stay the device's, since they define the raw data.
"""

from __future__ import annotations

import contextlib

import pyrealsense2 as rs

from covillm.camera.base import Camera, CameraError
from covillm.camera.software import intrinsics_from_rs
from covillm.config import CameraSettings
from covillm.geometry.intrinsics import Intrinsics


def connected_serials() -> list[str]:
    """Serial numbers of the RealSense devices librealsense sees now."""
    return [d.get_info(rs.camera_info.serial_number) for d in rs.context().query_devices()]


class RealSenseCamera(Camera):
    """Live depth frames from a connected D4xx, chosen by serial (or the first one found)."""

    def __init__(self, settings: CameraSettings | None = None) -> None:
        self.settings = settings or CameraSettings()
        self._pipeline: rs.pipeline | None = None
        self._intrinsics: Intrinsics | None = None

    @property
    def intrinsics(self) -> Intrinsics:
        if self._intrinsics is None:
            raise CameraError("RealSense camera is not started: intrinsics are read at start()")
        return self._intrinsics

    def start(self) -> None:
        if self._pipeline is not None:
            return
        s = self.settings
        serials = connected_serials()
        if not serials:
            raise CameraError(
                "no RealSense device connected (check the USB 3 cable and udev rules)"
            )
        if s.serial is not None and s.serial not in serials:
            raise CameraError(
                f"RealSense device {s.serial} not connected (connected: {', '.join(serials)})"
            )
        config = rs.config()
        if s.serial is not None:
            config.enable_device(s.serial)
        config.enable_stream(rs.stream.depth, s.width, s.height, rs.format.z16, s.fps)
        pipeline = rs.pipeline()
        try:
            profile = pipeline.start(config)
        except RuntimeError as exc:
            raise CameraError(
                f"cannot stream depth {s.width}x{s.height} Z16 at {s.fps} fps: {exc}"
            ) from exc
        try:
            stream = profile.get_stream(rs.stream.depth).as_video_stream_profile()
            scale = profile.get_device().first_depth_sensor().get_depth_scale()
            device_intrinsics = intrinsics_from_rs(stream.get_intrinsics(), scale)
        except RuntimeError as exc:
            pipeline.stop()
            raise CameraError(f"cannot read the depth stream's intrinsics: {exc}") from exc
        self._intrinsics = _override(device_intrinsics, s.intrinsics)
        self._pipeline = pipeline

    def stop(self) -> None:
        pipeline, self._pipeline = self._pipeline, None
        if pipeline is not None:
            with contextlib.suppress(RuntimeError):
                pipeline.stop()

    def read(self) -> rs.depth_frame:
        if self._pipeline is None:
            raise CameraError("RealSense camera is not started (call start() first)")
        timeout_ms = int(self.settings.timeout_s * 1000)
        try:
            ok, frames = self._pipeline.try_wait_for_frames(timeout_ms)
        except RuntimeError as exc:
            raise CameraError(f"RealSense device lost: {exc}") from exc
        depth = frames.get_depth_frame() if ok else None
        if not depth:
            raise CameraError(
                f"no depth frame from the RealSense within {self.settings.timeout_s} s"
            )
        return depth


def _override(device: Intrinsics, override: Intrinsics | None) -> Intrinsics:
    if override is None:
        return device
    if (override.width, override.height) != (device.width, device.height):
        raise CameraError(
            f"camera.intrinsics are for {override.width}x{override.height} but the stream is "
            f"{device.width}x{device.height}"
        )
    return override.model_copy(update={"depth_scale": device.depth_scale})
