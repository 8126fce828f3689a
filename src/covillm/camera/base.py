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
