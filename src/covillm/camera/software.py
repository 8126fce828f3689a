"""numpy depth images turned into real librealsense frames through ``rs.software_device``.

A software device is librealsense's own way to inject frames: the frames it produces are ordinary
``rs.depth_frame`` objects, so the SDK's post-processing blocks (disparity, spatial, temporal, hole
filling) and its recorder run on them exactly as on a live D435.

Two read-only sensor options make the frames complete:

* ``depth_units`` — metres per raw unit (``Intrinsics.depth_scale``), read by ``get_units()``;
* ``stereo_baseline`` — the stereo baseline in millimetres (50 mm on the D435). The disparity
  transform needs it: ``disparity = fx · B · 32 / Z`` (1/32-pixel units). Without it the transform
  passes frames through unchanged.

:meth:`SoftwareDepthDevice.add_colour` adds an RGB8 colour sensor beside depth, with the
depth→colour extrinsics registered the way a D435 reports them, so ``rs.align`` and the recorder
treat it as a real colour stream. librealsense's extrinsics ``E = (R, t)`` from stream a to b map
a point ``p_b = R p_a + t`` (``R`` stored column-major): depth→colour is ``T_colour_depth``.

:class:`SoftwareDepthDevice` builds the device; :class:`SoftwareDepthCamera` is the
:class:`~covillm.camera.base.Camera` on top of it, fed by any frame source (a callable or an
iterable of ``uint16`` HxW arrays). The twin's simulated D435 and the image backend use it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np
import pyrealsense2 as rs
from numpy.typing import NDArray

from covillm.camera.base import Camera, CameraError
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import invert, make_T

D435_BASELINE_M = 0.050
"""Distance between the D435's two infrared imagers (m)."""

FrameSource = Callable[[], NDArray[np.uint16] | None] | Iterable[NDArray[np.uint16]]
"""A callable returning the next frame (``None`` = no more), or an iterable of frames."""


def rs_intrinsics(intrinsics: Intrinsics) -> rs.intrinsics:
    """The librealsense form of :class:`Intrinsics` (Brown-Conrady model, five coefficients)."""
    out = rs.intrinsics()
    out.width = intrinsics.width
    out.height = intrinsics.height
    out.fx = intrinsics.fx
    out.fy = intrinsics.fy
    out.ppx = intrinsics.ppx
    out.ppy = intrinsics.ppy
    out.model = rs.distortion.brown_conrady
    out.coeffs = list(intrinsics.coeffs)
    return out


def intrinsics_from_rs(intr: rs.intrinsics, depth_scale: float) -> Intrinsics:
    """:class:`Intrinsics` from a librealsense stream profile's intrinsics and depth units.

    librealsense keeps these as float32; rounding to 7 significant digits gives back the decimal
    value that was written (0.0001, not 9.99999974e-05), so a recording round-trips exactly.
    """

    def f32(x: float) -> float:
        return float(f"{float(x):.7g}")

    coeffs = tuple(f32(c) for c in list(intr.coeffs)[:5])
    return Intrinsics(
        width=int(intr.width),
        height=int(intr.height),
        fx=f32(intr.fx),
        fy=f32(intr.fy),
        ppx=f32(intr.ppx),
        ppy=f32(intr.ppy),
        depth_scale=f32(depth_scale),
        coeffs=coeffs,
    )


def rs_extrinsics(T_b_a: NDArray[np.float64]) -> rs.extrinsics:
    """librealsense extrinsics from stream a to stream b, given ``T_b_a`` (a's frame in b):
    ``p_b = R p_a + t``, with ``R`` written column-major as librealsense stores it."""
    T = np.asarray(T_b_a, dtype=float)
    out = rs.extrinsics()
    out.rotation = [float(v) for v in T[:3, :3].flatten(order="F")]
    out.translation = [float(v) for v in T[:3, 3]]
    return out


def T_depth_colour_of(depth: rs.stream_profile, colour: rs.stream_profile) -> NDArray[np.float64]:
    """``T_depth_colour``, the colour optical frame in the depth frame, from the device's
    depth→colour extrinsics (which are ``T_colour_depth``)."""
    ext = depth.get_extrinsics_to(colour)
    R = np.asarray(ext.rotation, dtype=float).reshape(3, 3).T
    return invert(make_T(R, ext.translation))


def check_colour_image(image: Any, intrinsics: Intrinsics, what: str = "colour frame") -> NDArray:
    """Return ``image`` if it is an ``HxWx3`` ``uint8`` RGB image of the intrinsics' size."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.ndim != 3 \
            or image.shape[2] != 3:
        shape = getattr(image, "shape", type(image).__name__)
        raise CameraError(f"{what} must be an HxWx3 uint8 RGB image, got {shape}")
    if image.shape[:2] != (intrinsics.height, intrinsics.width):
        raise CameraError(
            f"{what} is {image.shape[1]}x{image.shape[0]} but the colour intrinsics say "
            f"{intrinsics.width}x{intrinsics.height}"
        )
    return image


def check_depth_image(depth: Any, intrinsics: Intrinsics, what: str = "depth frame") -> NDArray:
    """Return ``depth`` if it is a 2-D ``uint16`` image of the intrinsics' size, else raise."""
    if not isinstance(depth, np.ndarray):
        raise CameraError(f"{what} must be a numpy array, got {type(depth).__name__}")
    if depth.dtype != np.uint16:
        raise CameraError(f"{what} must be 16-bit depth (uint16), got {depth.dtype}")
    if depth.ndim != 2:
        raise CameraError(f"{what} must be a single-channel HxW image, got shape {depth.shape}")
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise CameraError(
            f"{what} is {depth.shape[1]}x{depth.shape[0]} but the intrinsics say "
            f"{intrinsics.width}x{intrinsics.height}"
        )
    return depth


def _video_stream(kind: rs.stream, uid: int, intrinsics: Intrinsics, fps: int, bpp: int,
                  fmt: rs.format) -> rs.video_stream:
    """One software video stream of ``intrinsics``' size and model."""
    stream = rs.video_stream()
    stream.type = kind
    stream.index = 0
    stream.uid = uid
    stream.width = intrinsics.width
    stream.height = intrinsics.height
    stream.fps = fps
    stream.bpp = bpp
    stream.fmt = fmt
    stream.intrinsics = rs_intrinsics(intrinsics)
    return stream


def _video_frame(pixels: NDArray[Any], bpp: int, width: int, frame_number: int,
                 timestamp_ms: float, profile: rs.stream_profile) -> rs.software_video_frame:
    """One software frame of ``pixels`` (``bpp`` bytes a pixel) on the hardware clock."""
    frame = rs.software_video_frame()
    frame.pixels = np.ascontiguousarray(pixels)
    frame.bpp = bpp
    frame.stride = bpp * width
    frame.timestamp = float(timestamp_ms)
    frame.domain = rs.timestamp_domain.hardware_clock
    frame.frame_number = int(frame_number)
    frame.profile = profile
    return frame


class SoftwareDepthDevice:
    """An ``rs.software_device`` with one depth sensor streaming Z16 at the given intrinsics.

    ``device`` is what :class:`rs.recorder` wraps; ``sensor`` and ``profile`` are the raw handles.
    :meth:`push` hands one numpy image to librealsense (the SDK copies the pixels).
    """

    def __init__(
        self,
        intrinsics: Intrinsics,
        fps: int = 30,
        baseline_m: float = D435_BASELINE_M,
        name: str = "CoViLLM software D435",
    ) -> None:
        if baseline_m <= 0:
            raise CameraError(f"stereo baseline must be positive, got {baseline_m} m")
        self.intrinsics = intrinsics
        self.fps = int(fps)
        self.device = rs.software_device()
        self.device.register_info(rs.camera_info.name, name)
        self.sensor = self.device.add_sensor("Stereo Module")
        stream = _video_stream(rs.stream.depth, 0, intrinsics, self.fps, 2, rs.format.z16)
        self.profile = self.sensor.add_video_stream(stream, True).as_video_stream_profile()
        self.sensor.add_read_only_option(rs.option.depth_units, float(intrinsics.depth_scale))
        self.sensor.add_read_only_option(rs.option.stereo_baseline, float(baseline_m * 1000.0))
        self.colour_intrinsics: Intrinsics | None = None
        self.colour_sensor: rs.software_sensor | None = None
        self.colour_profile: rs.video_stream_profile | None = None

    def add_colour(self, intrinsics: Intrinsics, T_depth_colour: NDArray[np.float64]) -> None:
        """Add an RGB8 colour sensor (``intrinsics``, at the depth's fps) whose optical frame is
        ``T_depth_colour`` in the depth frame. Call before the device is wrapped or started."""
        if self.colour_sensor is not None:
            raise CameraError("the software device already has a colour stream")
        T = np.asarray(T_depth_colour, dtype=float)
        if T.shape != (4, 4) or not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6):
            raise CameraError("T_depth_colour must be a 4x4 rigid transform")
        sensor = self.device.add_sensor("RGB Camera")
        stream = _video_stream(rs.stream.color, 1, intrinsics, self.fps, 3, rs.format.rgb8)
        profile = sensor.add_video_stream(stream, True).as_video_stream_profile()
        self.profile.register_extrinsics_to(profile, rs_extrinsics(invert(T)))
        self.colour_intrinsics = intrinsics
        self.colour_sensor, self.colour_profile = sensor, profile

    def push(self, depth: NDArray[np.uint16], frame_number: int, timestamp_ms: float) -> None:
        """Inject one validated ``uint16`` HxW image as the next depth frame."""
        self.sensor.on_video_frame(_video_frame(depth, 2, self.intrinsics.width, frame_number,
                                                timestamp_ms, self.profile))

    def push_colour(self, image: NDArray[np.uint8], frame_number: int,
                    timestamp_ms: float) -> None:
        """Inject one validated RGB ``uint8`` HxWx3 image as the next colour frame (give it the
        depth frame's timestamp so the two are matched into one frame set)."""
        if self.colour_sensor is None or self.colour_intrinsics is None:
            raise CameraError("the software device has no colour stream (call add_colour)")
        self.colour_sensor.on_video_frame(_video_frame(
            image, 3, self.colour_intrinsics.width, frame_number, timestamp_ms,
            self.colour_profile))


class SoftwareDepthCamera(Camera):
    """A :class:`Camera` whose frames come from numpy images, delivered as real ``rs.depth_frame``.

    Each :meth:`read` takes the next image from ``source``, checks it (``uint16``, HxW equal to the
    intrinsics), pushes it with frame number ``n`` and timestamp ``n / fps`` seconds, and returns
    the librealsense frame. A source that runs out raises :class:`CameraError`.
    """

    def __init__(
        self,
        intrinsics: Intrinsics,
        source: FrameSource,
        fps: int = 30,
        baseline_m: float = D435_BASELINE_M,
        timeout_s: float = 2.0,
    ) -> None:
        self._intrinsics = intrinsics
        self._source = source
        self._next: Callable[[], NDArray[np.uint16] | None] | None = None
        self.fps = int(fps)
        self.baseline_m = float(baseline_m)
        self.timeout_s = float(timeout_s)
        self._device: SoftwareDepthDevice | None = None
        self._queue: rs.frame_queue | None = None
        self._count = 0

    @property
    def intrinsics(self) -> Intrinsics:
        return self._intrinsics

    @property
    def frames_read(self) -> int:
        return self._count

    def start(self) -> None:
        if self._device is not None:
            return
        self._next = _as_callable(self._source)
        try:
            device = SoftwareDepthDevice(self._intrinsics, self.fps, self.baseline_m)
            queue = rs.frame_queue(4, keep_frames=True)
            device.sensor.open(device.profile)
            device.sensor.start(queue)
        except RuntimeError as exc:
            raise CameraError(f"cannot start the software depth device: {exc}") from exc
        self._device, self._queue, self._count = device, queue, 0

    def stop(self) -> None:
        device, self._device, self._queue = self._device, None, None
        if device is None:
            return
        for step in (device.sensor.stop, device.sensor.close):
            with contextlib.suppress(RuntimeError):
                step()

    def read(self) -> rs.depth_frame:
        if self._device is None or self._queue is None or self._next is None:
            raise CameraError("software depth camera is not started (call start() first)")
        depth = self._next()
        if depth is None:
            raise CameraError(f"frame source ended after {self._count} frames")
        depth = check_depth_image(depth, self._intrinsics)
        self._count += 1
        self._device.push(depth, self._count, self._count * 1000.0 / self.fps)
        ok, frame = self._queue.try_wait_for_frame(int(self.timeout_s * 1000))
        if not ok:
            raise CameraError(f"software depth device delivered no frame within {self.timeout_s} s")
        return frame.as_depth_frame()


def _as_callable(source: FrameSource) -> Callable[[], NDArray[np.uint16] | None]:
    if isinstance(source, np.ndarray):
        raise CameraError(
            "frame source must yield frames, not be one image: pass itertools.repeat(image)"
        )
    if isinstance(source, Iterable):
        iterator: Iterator[NDArray[np.uint16]] = iter(source)
        return lambda: next(iterator, None)
    if callable(source):
        return source
    raise CameraError(f"frame source must be callable or iterable, got {type(source).__name__}")
