"""Build a camera from a small per-backend config (one dataclass per kind, LeRobot style).

``make_camera(config)`` looks the config's class up in a registry. The live D435, recordings and
depth images register here; other backends (the twin's simulated D435) call
:func:`register_camera` from their own package, so this module never imports them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from covillm.camera.base import Camera, CameraError
from covillm.camera.software import D435_BASELINE_M
from covillm.config import CameraSettings
from covillm.geometry.intrinsics import Intrinsics


@dataclass
class RealSenseCameraConfig:
    """A live D4xx: stream size, rate, serial and optional intrinsics override."""

    settings: CameraSettings = field(default_factory=CameraSettings)
    type: str = field(default="realsense", init=False)


@dataclass
class RecordingCameraConfig:
    """A librealsense recording (``.db3``, or ``.bag`` where the SDK reads it)."""

    path: Path
    timeout_s: float = 2.0
    type: str = field(default="recording", init=False)


@dataclass
class ImageCameraConfig:
    """A 16-bit depth PNG with its intrinsics (an :class:`Intrinsics` or a JSON path)."""

    depth_png: Path
    intrinsics: Intrinsics | Path
    fps: int = 30
    baseline_m: float = D435_BASELINE_M
    type: str = field(default="images", init=False)


_BUILDERS: dict[type, Callable[[Any], Camera]] = {}


def register_camera(config_type: type, builder: Callable[[Any], Camera]) -> None:
    """Teach :func:`make_camera` a new backend: ``builder(config) -> Camera``."""
    _BUILDERS[config_type] = builder


def make_camera(config: Any) -> Camera:
    """The camera described by ``config`` (not started)."""
    builder = _BUILDERS.get(type(config))
    if builder is None:
        known = ", ".join(sorted(t.__name__ for t in _BUILDERS))
        raise CameraError(f"no camera backend for {type(config).__name__} (known: {known})")
    return builder(config)


def _realsense(config: RealSenseCameraConfig) -> Camera:
    from covillm.camera.realsense import RealSenseCamera

    return RealSenseCamera(config.settings)


def _recording(config: RecordingCameraConfig) -> Camera:
    from covillm.camera.recording import RecordingCamera

    return RecordingCamera(config.path, timeout_s=config.timeout_s)


def _images(config: ImageCameraConfig) -> Camera:
    from covillm.camera.images import DepthImageCamera

    return DepthImageCamera(
        config.depth_png, config.intrinsics, fps=config.fps, baseline_m=config.baseline_m
    )


register_camera(RealSenseCameraConfig, _realsense)
register_camera(RecordingCameraConfig, _recording)
register_camera(ImageCameraConfig, _images)
