"""A live Intel RealSense D435 (or any D4xx) streaming depth through ``rs.pipeline``.

The stream is Z16 at ``CameraSettings.width x height`` and ``fps`` (the paper: 640x480 at 30 fps).
After :meth:`RealSenseCamera.start` the intrinsics are the device's own (read from the depth
stream profile) and the depth units come from the depth sensor (``get_depth_scale()``, m/unit).
``CameraSettings.intrinsics`` replaces the lens parameters (e.g. after a recalibration); the
depth units always stay the device's, since they define the raw data.

With ``CameraSettings.colour`` the RGB8 colour stream runs beside depth. :meth:`read_colour`
gives the colour frame of the last :meth:`read`: raw (colour intrinsics, ``T_depth_colour`` from
the device's depth→colour extrinsics, whose rotation librealsense stores column-major), or
aligned to depth by ``rs.align(rs.stream.depth)`` (depth intrinsics, identity extrinsic).
"""

from __future__ import annotations

import contextlib

import numpy as np
import pyrealsense2 as rs

from covillm.camera.base import Camera, CameraError, ColourFrame
from covillm.camera.software import T_depth_colour_of, intrinsics_from_rs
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
        self._colour_intrinsics: Intrinsics | None = None
        self._T_depth_colour = np.eye(4)
        self._frames: rs.composite_frame | None = None
        self._align = rs.align(rs.stream.depth)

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
        if s.colour:
            config.enable_stream(rs.stream.color, s.colour_width, s.colour_height,
                                 rs.format.rgb8, s.fps)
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
            if s.colour:
                colour = profile.get_stream(rs.stream.color).as_video_stream_profile()
                self._colour_intrinsics = intrinsics_from_rs(colour.get_intrinsics(), scale)
                self._T_depth_colour = T_depth_colour_of(stream, colour)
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
        self._frames = frames
        return depth

    def read_colour(self, aligned: bool = False) -> ColourFrame | None:
        if not self.settings.colour or self._colour_intrinsics is None:
            return None
        if self._frames is None:
            self.read()
        assert self._frames is not None
        frames = self._align.process(self._frames) if aligned else self._frames
        colour = frames.get_color_frame()
        if not colour:
            raise CameraError("the RealSense frame set has no colour frame")
        image = np.array(np.asanyarray(colour.get_data()), dtype=np.uint8, copy=True)
        if aligned:
            return ColourFrame(image, self.intrinsics, np.eye(4), colour.get_timestamp() / 1000)
        return ColourFrame(image, self._colour_intrinsics, self._T_depth_colour.copy(),
                           colour.get_timestamp() / 1000)


def _override(device: Intrinsics, override: Intrinsics | None) -> Intrinsics:
    if override is None:
        return device
    if (override.width, override.height) != (device.width, device.height):
        raise CameraError(
            f"camera.intrinsics are for {override.width}x{override.height} but the stream is "
            f"{device.width}x{device.height}"
        )
    return override.model_copy(update={"depth_scale": device.depth_scale})
