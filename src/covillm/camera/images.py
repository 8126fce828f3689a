"""Depth images on disk as a camera: a 16-bit PNG plus its intrinsics, as librealsense frames.

The PNG holds raw depth units (``uint16``, 0 = no data; one unit = ``depth_scale`` metres,
1 mm unless the intrinsics JSON says otherwise), exactly what a D435 streams. The image is pushed
through :class:`~covillm.camera.software.SoftwareDepthCamera`, repeated for every frame of a burst,
so it meets the very same librealsense filters as live frames.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import cv2
import numpy as np
import pyrealsense2 as rs
from numpy.typing import NDArray

from covillm.camera.base import Camera
from covillm.camera.software import D435_BASELINE_M, SoftwareDepthCamera
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics


def load_depth_png(path: str | Path, intrinsics: Intrinsics) -> NDArray[np.uint16]:
    """Read a 16-bit single-channel depth PNG that matches ``intrinsics``; else :class:`InputError`.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"depth image not found: {path}")
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise InputError(f"depth image {path} is not a readable image file")
    if image.ndim != 2:
        raise InputError(
            f"depth image {path} has {image.shape[2]} channels; a depth PNG is single-channel "
            "16-bit (a colour image is not depth)"
        )
    if image.dtype != np.uint16:
        bits = image.dtype.itemsize * 8
        raise InputError(
            f"depth image {path} is {bits}-bit {image.dtype}; a depth PNG must be 16-bit "
            f"(1 unit = depth_scale = {intrinsics.depth_scale} m)"
        )
    if image.shape != (intrinsics.height, intrinsics.width):
        raise InputError(
            f"depth image {path} is {image.shape[1]}x{image.shape[0]} but the intrinsics say "
            f"{intrinsics.width}x{intrinsics.height}"
        )
    if not image.any():
        raise InputError(f"depth image {path} holds no depth (every pixel is 0)")
    return np.asarray(image, dtype=np.uint16)


class DepthImageCamera(Camera):
    """A :class:`Camera` that streams one depth PNG again and again as real ``rs.depth_frame``.

    ``intrinsics`` is an :class:`Intrinsics` or the path of its JSON file. The image is read and
    checked when the camera is built, so a bad file fails before any capture starts.
    """

    def __init__(
        self,
        depth_png: str | Path,
        intrinsics: Intrinsics | str | Path,
        fps: int = 30,
        baseline_m: float = D435_BASELINE_M,
    ) -> None:
        if not isinstance(intrinsics, Intrinsics):
            intrinsics = Intrinsics.from_json(intrinsics)
        self.path = Path(depth_png)
        self.image = load_depth_png(self.path, intrinsics)
        self._camera = SoftwareDepthCamera(
            intrinsics, itertools.repeat(self.image), fps=fps, baseline_m=baseline_m
        )

    @property
    def intrinsics(self) -> Intrinsics:
        return self._camera.intrinsics

    def start(self) -> None:
        self._camera.start()

    def stop(self) -> None:
        self._camera.stop()

    def read(self) -> rs.depth_frame:
        return self._camera.read()
