"""The camera interface every depth source implements, and the frame it delivers.

Every backend — a live D435, a recording played back, depth images on disk, the twin's simulated
D435 — hands out *librealsense* depth frames (``rs.depth_frame``), so exactly the same processing
blocks run on all of them. :class:`DepthFrame` is the numpy view taken after filtering.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from types import TracebackType

import numpy as np
import pyrealsense2 as rs
from numpy.typing import NDArray

from covillm.errors import CovillmError
from covillm.geometry.intrinsics import Intrinsics


class CameraError(CovillmError):
    """The camera is missing, disconnected, stopped delivering frames, or sent a bad frame."""


@dataclass
class DepthFrame:
    """One depth image with what is needed to turn its pixels into base-frame points.

    ``depth`` holds raw units (uint16, 0 = no data); ``depth_m`` is it in metres.
    ``T_base_flange`` is the flange pose when the frame was taken, if a robot carried the camera.
    """

    depth: NDArray[np.uint16]
    intrinsics: Intrinsics
    timestamp_s: float = 0.0
    frame_number: int = 0
    T_base_flange: NDArray[np.float64] | None = None
    meta: dict[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.depth.dtype != np.uint16 or self.depth.ndim != 2:
            raise CameraError(
                f"depth must be a 2-D uint16 image, got {self.depth.dtype} {self.depth.shape}"
            )
        if self.depth.shape != (self.intrinsics.height, self.intrinsics.width):
            raise CameraError(
                f"depth is {self.depth.shape[1]}x{self.depth.shape[0]} but the intrinsics say "
                f"{self.intrinsics.width}x{self.intrinsics.height}"
            )

    @property
    def depth_m(self) -> NDArray[np.float64]:
        return self.depth.astype(np.float64) * self.intrinsics.depth_scale


@dataclass
class ColourFrame:
    """One RGB image (H x W x 3, uint8) from the camera's colour stream.

    ``T_depth_colour`` is the colour optical frame's pose in the depth frame (identity when the
    image was aligned to depth with ``rs.align``, whose intrinsics are then the depth's).
    """

    image: NDArray[np.uint8]
    intrinsics: Intrinsics
    T_depth_colour: NDArray[np.float64] = field(default_factory=lambda: np.eye(4))
    timestamp_s: float = 0.0

    def __post_init__(self) -> None:
        if self.image.dtype != np.uint8 or self.image.ndim != 3 or self.image.shape[2] != 3:
            raise CameraError(f"colour must be an HxWx3 uint8 image, got {self.image.shape}")
        if self.image.shape[:2] != (self.intrinsics.height, self.intrinsics.width):
            raise CameraError("colour image size does not match its intrinsics")


class Camera(ABC):
    """A source of raw librealsense depth frames.

    Use as a context manager (``with camera: ...``) or call :meth:`start`/:meth:`stop`.
    """

    @abstractmethod
    def start(self) -> None:
        """Open the device or file and begin streaming. Raises :class:`CameraError`."""

    @abstractmethod
    def stop(self) -> None:
        """Stop streaming and release the device. Safe to call twice."""

    @property
    @abstractmethod
    def intrinsics(self) -> Intrinsics:
        """Depth intrinsics (with ``depth_scale``) of the stream; valid after :meth:`start`."""

    @abstractmethod
    def read(self) -> rs.depth_frame:
        """The next raw depth frame. Raises :class:`CameraError` on timeout or loss."""

    def read_colour(self, aligned: bool = False) -> ColourFrame | None:
        """The colour image taken with the last depth frame: as the colour imager saw it, or
        ``aligned`` to the depth image (pixel for pixel, depth intrinsics). ``None`` when this
        backend has no colour stream (the default, so depth-only backends need not change)."""
        return None

    def __enter__(self) -> Camera:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
