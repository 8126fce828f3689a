"""librealsense recordings: play one back as a camera, or write any depth stream to one.

* :class:`RecordingCamera` plays a ``.db3`` (rosbag2, what librealsense 2.59 writes) or a ``.bag``
  (if the SDK build still reads it) through ``rs.pipeline`` with ``enable_device_from_file``;
  playback is *not* real-time, so no frame is dropped and the frames come back bit-exact.
* :class:`RecordingWriter` records numpy images or ``rs.depth_frame`` to ``.db3`` with
  ``rs.recorder`` wrapped around a :class:`~covillm.camera.software.SoftwareDepthDevice`, so a
  live, image or simulated stream is stored with its intrinsics, depth units and stereo baseline.
  :func:`record` reads ``n_frames`` from any started :class:`Camera` into one.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path
from types import TracebackType

import numpy as np
import pyrealsense2 as rs
from numpy.typing import NDArray

from covillm.camera.base import Camera, CameraError
from covillm.camera.software import (
    D435_BASELINE_M,
    SoftwareDepthDevice,
    check_depth_image,
    intrinsics_from_rs,
)
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics

PLAYBACK_SUFFIXES = (".db3", ".bag")


class RecordingCamera(Camera):
    """Depth frames of a recording, in order, each exactly once (no repeat, no drops).

    Playback reads ahead only as fast as frames are taken. The SDK's frame pool holds 32 frames:
    a reader that keeps more than that alive makes later ones drop, so copy what you keep.
    """

    def __init__(self, path: str | Path, timeout_s: float = 2.0) -> None:
        self.path = Path(path)
        self.timeout_s = float(timeout_s)
        self._pipeline: rs.pipeline | None = None
        self._playback: rs.playback | None = None
        self._intrinsics: Intrinsics | None = None
        self._count = 0

    @property
    def intrinsics(self) -> Intrinsics:
        if self._intrinsics is None:
            raise CameraError("recording is not started: intrinsics are read at start()")
        return self._intrinsics

    @property
    def frames_read(self) -> int:
        return self._count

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
        self._pipeline, self._playback, self._count = pipeline, playback, 0

    def stop(self) -> None:
        pipeline, playback = self._pipeline, self._playback
        self._pipeline, self._playback = None, None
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
                return frames.get_depth_frame()
            if ended:
                raise CameraError(f"recording {self.path} ended after {self._count} frames")
            if time.monotonic() > deadline:
                raise CameraError(
                    f"recording {self.path} delivered no frame within {self.timeout_s} s"
                )


class RecordingWriter:
    """Write depth images to a ``.db3`` recording with ``rs.recorder``.

    Each :meth:`write` pushes one frame through a software D435 that the recorder wraps and waits
    until librealsense has delivered (and so recorded) it. :meth:`close` finishes the file.
    """

    def __init__(
        self,
        path: str | Path,
        intrinsics: Intrinsics,
        fps: int = 30,
        baseline_m: float = D435_BASELINE_M,
        timeout_s: float = 2.0,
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
        self._device: SoftwareDepthDevice | None = SoftwareDepthDevice(intrinsics, fps, baseline_m)
        self.path.unlink(missing_ok=True)
        try:
            self._recorder: rs.recorder | None = rs.recorder(str(self.path), self._device.device)
            self._sensor: rs.sensor | None = self._recorder.query_sensors()[0]
            self._queue: rs.frame_queue | None = rs.frame_queue(4, keep_frames=True)
            self._sensor.open(self._sensor.get_stream_profiles()[0])
            self._sensor.start(self._queue)
        except RuntimeError as exc:
            raise CameraError(f"cannot record to {self.path}: {exc}") from exc

    def write(
        self,
        depth: NDArray[np.uint16] | rs.depth_frame,
        timestamp_ms: float | None = None,
    ) -> None:
        """Record one frame (numpy ``uint16`` HxW, or a librealsense depth frame's pixels).

        ``timestamp_ms`` defaults to the frame's own timestamp, else ``n · 1000 / fps``.
        """
        if self._device is None or self._queue is None:
            raise CameraError(f"recording {self.path} is closed")
        if isinstance(depth, rs.frame):
            if timestamp_ms is None:
                timestamp_ms = float(depth.get_timestamp())
            depth = np.asanyarray(depth.get_data())
        image = check_depth_image(depth, self.intrinsics, "recorded frame")
        self.frames_written += 1
        if timestamp_ms is None:
            timestamp_ms = self.frames_written * 1000.0 / self.fps
        self._device.push(image, self.frames_written, timestamp_ms)
        ok, _ = self._queue.try_wait_for_frame(int(self.timeout_s * 1000))
        if not ok:
            raise CameraError(f"recorder did not take frame {self.frames_written} of {self.path}")

    def close(self) -> None:
        """Stop the recorder and release it, which finishes the file. Safe to call twice."""
        sensor, self._sensor = self._sensor, None
        if sensor is not None:
            for step in (sensor.stop, sensor.close):
                with contextlib.suppress(RuntimeError):
                    step()
        self._queue = None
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


def record(camera: Camera, path: str | Path, n_frames: int, fps: int = 30) -> Path:
    """Read ``n_frames`` raw frames from a started ``camera`` into a ``.db3`` at ``path``.

    The stereo baseline is taken from the frames' sensor when it reports one (a live D435 or a
    software device), else the D435's 50 mm.
    """
    if n_frames < 1:
        raise CameraError(f"record needs at least one frame, got {n_frames}")
    first = camera.read()
    with RecordingWriter(path, camera.intrinsics, fps, _baseline_m(first)) as writer:
        writer.write(first)
        for _ in range(n_frames - 1):
            writer.write(camera.read())
    return Path(path)


def _baseline_m(frame: rs.frame) -> float:
    try:
        sensor = rs.sensor.from_frame(frame)
        if sensor.supports(rs.option.stereo_baseline):
            return float(sensor.get_option(rs.option.stereo_baseline)) / 1000.0
    except RuntimeError:
        pass
    return D435_BASELINE_M
