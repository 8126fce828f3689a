"""librealsense recordings: play one back as a camera, or write any depth stream to one.

* :class:`RecordingCamera` plays a ``.db3`` (rosbag2, what librealsense 2.59 writes) or a ``.bag``
  (if the SDK build still reads it) through ``rs.pipeline`` with ``enable_device_from_file``;
  playback is *not* real-time, so no frame is dropped and the frames come back bit-exact.
  When the recording holds a colour stream, :meth:`RecordingCamera.read_colour` gives the colour
  frame matched with the last depth frame, exactly as the live backend does: raw (colour
  intrinsics, ``T_depth_colour`` from the recorded depth→colour extrinsics) or aligned to depth
  by ``rs.align(rs.stream.depth)`` (depth intrinsics, identity extrinsic). Without one it is
  ``None``.
* :class:`RecordingWriter` records numpy images or ``rs.depth_frame`` to ``.db3`` with
  ``rs.recorder`` wrapped around a :class:`~covillm.camera.software.SoftwareDepthDevice`, so a
  live, image or simulated stream is stored with its intrinsics, depth units and stereo baseline,
  and, given ``colour_intrinsics``, an RGB8 colour stream with its extrinsics.
  :func:`record` reads ``n_frames`` from any started :class:`Camera` into one (with its colour).
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from types import TracebackType

import numpy as np
import pyrealsense2 as rs
from numpy.typing import NDArray

from covillm.camera.base import Camera, CameraError, ColourFrame
from covillm.camera.software import (
    D435_BASELINE_M,
    SoftwareDepthDevice,
    T_depth_colour_of,
    check_colour_image,
    check_depth_image,
    intrinsics_from_rs,
)
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics

PLAYBACK_SUFFIXES = (".db3", ".bag")

_TO_RGB = {
    rs.format.rgb8: lambda a: a,
    rs.format.bgr8: lambda a: a[:, :, ::-1],
    rs.format.rgba8: lambda a: a[:, :, :3],
    rs.format.bgra8: lambda a: a[:, :, 2::-1],
}
"""The recorded colour formats read back, each to RGB (a D435 streams rgb8 unless asked)."""


class RecordingCamera(Camera):
    """Depth frames of a recording, in order, each exactly once (no repeat, no drops).

    Playback reads ahead only as fast as frames are taken. The SDK's frame pool holds 32 frames:
    a reader that keeps more than that alive makes later ones drop, so copy what you keep.

    A colour stream, when recorded, is played beside depth; :meth:`read_colour` takes the colour
    of the last frame set that held both (the recorded frame sets pair them one to one).
    """

    def __init__(self, path: str | Path, timeout_s: float = 2.0) -> None:
        self.path = Path(path)
        self.timeout_s = float(timeout_s)
        self._pipeline: rs.pipeline | None = None
        self._playback: rs.playback | None = None
        self._intrinsics: Intrinsics | None = None
        self._colour_intrinsics: Intrinsics | None = None
        self._T_depth_colour = np.eye(4)
        self._colour_format: rs.format | None = None
        self._pair: rs.composite_frame | None = None
        self._align = rs.align(rs.stream.depth)
        self._count = 0

    @property
    def intrinsics(self) -> Intrinsics:
        if self._intrinsics is None:
            raise CameraError("recording is not started: intrinsics are read at start()")
        return self._intrinsics

    @property
    def frames_read(self) -> int:
        return self._count

    @property
    def has_colour(self) -> bool:
        """Whether the recording holds a colour stream (known after :meth:`start`)."""
        return self._colour_intrinsics is not None

    @property
    def colour_intrinsics(self) -> Intrinsics | None:
        """The recorded colour stream's own intrinsics, ``None`` without one."""
        return self._colour_intrinsics

    def start(self) -> None:
        if self._pipeline is not None:
            return
        if not self.path.is_file():
            raise InputError(f"recording not found: {self.path}")
        if self.path.suffix.lower() not in PLAYBACK_SUFFIXES:
            raise InputError(
                f"recording {self.path} must be a librealsense .db3 or .bag file"
            )
        config = rs.config()
        config.enable_device_from_file(str(self.path), repeat_playback=False)
        pipeline = rs.pipeline()
        try:
            # Resolve first and switch real-time off *before* start: the pipeline then starts this
            # very playback device. Switching after start() loses the first frames (measured).
            config.resolve(rs.pipeline_wrapper(pipeline)).get_device().as_playback().set_real_time(
                False
            )
            profile = pipeline.start(config)
        except RuntimeError as exc:
            raise InputError(f"cannot play recording {self.path}: {exc}") from exc
        try:
            device = profile.get_device()
            playback = device.as_playback()
            if playback.is_real_time():
                playback.set_real_time(False)
            stream = profile.get_stream(rs.stream.depth).as_video_stream_profile()
            scale = device.first_depth_sensor().get_depth_scale()
            self._intrinsics = intrinsics_from_rs(stream.get_intrinsics(), scale)
        except (RuntimeError, ValueError) as exc:
            pipeline.stop()
            raise InputError(f"recording {self.path} holds no usable depth stream: {exc}") from exc
        try:
            self._open_colour(profile, stream, scale)
        except InputError:
            pipeline.stop()
            raise
        self._pipeline, self._playback, self._count, self._pair = pipeline, playback, 0, None

    def _open_colour(self, profile: rs.pipeline_profile, depth: rs.video_stream_profile,
                     scale: float) -> None:
        """Read the colour stream's lens, format and extrinsics, if the recording has one."""
        self._colour_intrinsics, self._colour_format = None, None
        self._T_depth_colour = np.eye(4)
        colour = next((s for s in profile.get_streams() if s.stream_type() == rs.stream.color),
                      None)
        if colour is None:
            return
        if colour.format() not in _TO_RGB:
            raise InputError(
                f"recording {self.path}: colour stream format {colour.format()} is not read "
                f"(known: {', '.join(str(f) for f in _TO_RGB)})"
            )
        try:
            video = colour.as_video_stream_profile()
            intrinsics = intrinsics_from_rs(video.get_intrinsics(), scale)
            self._T_depth_colour = T_depth_colour_of(depth, video)
        except RuntimeError as exc:
            raise InputError(
                f"recording {self.path}: the colour stream lacks intrinsics or extrinsics: {exc}"
            ) from exc
        self._colour_intrinsics, self._colour_format = intrinsics, colour.format()

    def stop(self) -> None:
        pipeline, playback = self._pipeline, self._playback
        self._pipeline, self._playback, self._pair = None, None, None
        if pipeline is not None:
            # pause first: stopping while the playback thread still dispatches a frame can abort
            # the process (librealsense playback_sensor race, issue #9446)
            with contextlib.suppress(RuntimeError):
                if playback is not None:
                    playback.pause()
            with contextlib.suppress(RuntimeError):
                pipeline.stop()

    def read(self) -> rs.depth_frame:
        if self._pipeline is None or self._playback is None:
            raise CameraError("recording is not started (call start() first)")
        deadline = time.monotonic() + self.timeout_s
        while True:
            ended = self._playback.current_status() == rs.playback_status.stopped
            # once the file is read to the end, wait a little longer for frames still in flight
            ok, frames = self._pipeline.try_wait_for_frames(200 if ended else 50)
            if ok and frames.get_depth_frame():
                self._count += 1
                if self.has_colour and frames.get_color_frame():
                    self._pair = frames
                return frames.get_depth_frame()
            if ended:
                raise CameraError(f"recording {self.path} ended after {self._count} frames")
            if time.monotonic() > deadline:
                raise CameraError(
                    f"recording {self.path} delivered no frame within {self.timeout_s} s"
                )


    def read_colour(self, aligned: bool = False) -> ColourFrame | None:
        """The colour matched with the last depth frame read (raw, or ``aligned`` to depth with
        ``rs.align``); ``None`` when the recording has no colour stream."""
        if self._colour_intrinsics is None:
            return None
        if self._pipeline is None:
            raise CameraError("recording is not started (call start() first)")
        if self._count == 0:
            self.read()
        if self._pair is None:
            raise CameraError(
                f"recording {self.path} delivered no colour frame with its first "
                f"{self._count} depth frames"
            )
        frames = self._align.process(self._pair) if aligned else self._pair
        colour = frames.get_color_frame()
        if not colour:
            raise CameraError(f"recording {self.path}: the frame set has no colour frame")
        assert self._colour_format is not None
        raw = np.asanyarray(colour.get_data())
        image = np.array(_TO_RGB[self._colour_format](raw), dtype=np.uint8, copy=True)
        stamp = colour.get_timestamp() / 1000.0
        if aligned:
            return ColourFrame(image, self.intrinsics, np.eye(4), stamp)
        return ColourFrame(image, self._colour_intrinsics, self._T_depth_colour.copy(), stamp)


class RecordingWriter:
    """Write depth images to a ``.db3`` recording with ``rs.recorder``.

    Each :meth:`write` pushes one frame through a software D435 that the recorder wraps and waits
    until librealsense has delivered (and so recorded) it. :meth:`close` finishes the file.
    With ``colour_intrinsics`` the device also has an RGB8 colour sensor whose optical frame is
    ``T_depth_colour`` in the depth frame; each write may then carry the colour image taken with
    the depth frame (same timestamp, so playback pairs them).
    """

    def __init__(
        self,
        path: str | Path,
        intrinsics: Intrinsics,
        fps: int = 30,
        baseline_m: float = D435_BASELINE_M,
        timeout_s: float = 2.0,
        colour_intrinsics: Intrinsics | None = None,
        T_depth_colour: NDArray[np.float64] | None = None,
    ) -> None:
        self.path = Path(path)
        if self.path.suffix.lower() != ".db3":
            raise InputError(f"recordings are written as .db3 (librealsense 2.59): {self.path}")
        if not self.path.parent.is_dir():
            raise InputError(f"folder for recording {self.path} does not exist")
        self.intrinsics = intrinsics
        self.fps = int(fps)
        self.timeout_s = float(timeout_s)
        self.frames_written = 0
        self.colour_intrinsics = colour_intrinsics
        self._device: SoftwareDepthDevice | None = SoftwareDepthDevice(intrinsics, fps, baseline_m)
        if colour_intrinsics is not None:
            self._device.add_colour(
                colour_intrinsics, np.eye(4) if T_depth_colour is None else T_depth_colour
            )
        self.path.unlink(missing_ok=True)
        self._sensors: list[rs.sensor] = []
        self._queues: list[rs.frame_queue] = []
        try:
            self._recorder: rs.recorder | None = rs.recorder(str(self.path), self._device.device)
            for sensor in self._recorder.query_sensors():
                queue = rs.frame_queue(4, keep_frames=True)
                sensor.open(sensor.get_stream_profiles()[0])
                sensor.start(queue)
                self._sensors.append(sensor)
                self._queues.append(queue)
        except RuntimeError as exc:
            self.close()
            raise CameraError(f"cannot record to {self.path}: {exc}") from exc

    def write(
        self,
        depth: NDArray[np.uint16] | rs.depth_frame,
        timestamp_ms: float | None = None,
        colour: NDArray[np.uint8] | ColourFrame | None = None,
    ) -> None:
        """Record one frame (numpy ``uint16`` HxW, or a librealsense depth frame's pixels) and,
        when the writer has a colour stream, the RGB ``uint8`` HxWx3 image taken with it (raw,
        at the colour intrinsics; a :class:`ColourFrame` must not be one aligned to depth).

        ``timestamp_ms`` defaults to the frame's own timestamp, else ``n · 1000 / fps``.
        """
        if self._device is None or not self._queues:
            raise CameraError(f"recording {self.path} is closed")
        if isinstance(depth, rs.frame):
            if timestamp_ms is None:
                timestamp_ms = float(depth.get_timestamp())
            depth = np.asanyarray(depth.get_data())
        image = check_depth_image(depth, self.intrinsics, "recorded frame")
        rgb = None if colour is None else self._colour_image(colour)
        self.frames_written += 1
        if timestamp_ms is None:
            timestamp_ms = self.frames_written * 1000.0 / self.fps
        self._device.push(image, self.frames_written, timestamp_ms)
        self._wait(0, "frame")
        if rgb is not None:
            self._device.push_colour(rgb, self.frames_written, timestamp_ms)
            self._wait(1, "colour frame")

    def _colour_image(self, colour: NDArray[np.uint8] | ColourFrame) -> NDArray[np.uint8]:
        if self.colour_intrinsics is None:
            raise CameraError(
                f"recording {self.path} has no colour stream (give colour_intrinsics)"
            )
        if isinstance(colour, ColourFrame):
            if colour.intrinsics != self.colour_intrinsics:
                raise CameraError(
                    "the colour frame's intrinsics are not the recording's colour intrinsics "
                    "(record the raw colour, not one aligned to depth)"
                )
            colour = colour.image
        return check_colour_image(colour, self.colour_intrinsics, "recorded colour frame")

    def _wait(self, k: int, what: str) -> None:
        ok, _ = self._queues[k].try_wait_for_frame(int(self.timeout_s * 1000))
        if not ok:
            raise CameraError(f"recorder did not take {what} {self.frames_written} of {self.path}")

    def close(self) -> None:
        """Stop the recorder and release it, which finishes the file. Safe to call twice."""
        sensors, self._sensors = self._sensors, []
        for sensor in sensors:
            for step in (sensor.stop, sensor.close):
                with contextlib.suppress(RuntimeError):
                    step()
        self._queues = []
        self._recorder = None
        self._device = None

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def record(camera: Camera, path: str | Path, n_frames: int, fps: int = 30,
           colour: bool = True) -> Path:
    """Read ``n_frames`` raw frames from a started ``camera`` into a ``.db3`` at ``path``.

    The stereo baseline is taken from the frames' sensor when it reports one (a live D435 or a
    software device), else the D435's 50 mm. With ``colour`` and a camera that has a colour
    stream, each frame's raw colour (``read_colour()``) is recorded with its intrinsics and
    ``T_depth_colour``, so the recording plays back aligned colour too.
    """
    if n_frames < 1:
        raise CameraError(f"record needs at least one frame, got {n_frames}")
    first = camera.read()
    rgb = camera.read_colour() if colour else None
    with RecordingWriter(
        path, camera.intrinsics, fps, _baseline_m(first),
        colour_intrinsics=None if rgb is None else rgb.intrinsics,
        T_depth_colour=None if rgb is None else rgb.T_depth_colour,
    ) as writer:
        writer.write(first, colour=rgb)
        for _ in range(n_frames - 1):
            frame = camera.read()
            writer.write(frame, colour=camera.read_colour() if rgb is not None else None)
    return Path(path)


def _baseline_m(frame: rs.frame) -> float:
    try:
        sensor = rs.sensor.from_frame(frame)
        if sensor.supports(rs.option.stereo_baseline):
            return float(sensor.get_option(rs.option.stereo_baseline)) / 1000.0
    except RuntimeError:
        pass
    return D435_BASELINE_M
