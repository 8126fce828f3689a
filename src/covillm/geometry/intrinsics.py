"""Pinhole intrinsics with Brown-Conrady distortion, and pixel deprojection.

For a pixel ``(u, v)`` with depth ``z`` (metres, along the optical axis), the camera-frame point is

    x_n, y_n = undistort((u - ppx) / fx, (v - ppy) / fy)
    p_camera = (x_n · z, y_n · z, z)

The camera frame is the RealSense depth frame: +x right, +y down, +z forward out of the lens.
With all distortion coefficients zero (the D435 depth stream), ``undistort`` is the identity and
this is exactly the paper's Eye2Hand pixel term.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from covillm.errors import InputError, describe_validation


class Intrinsics(BaseModel):
    """Image size, focal lengths and principal point in pixels, depth units, distortion."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    width: int = Field(gt=0, le=8192)
    height: int = Field(gt=0, le=8192)
    fx: float = Field(gt=0)
    fy: float = Field(gt=0)
    ppx: float
    ppy: float
    depth_scale: float = Field(default=0.001, gt=0, le=1.0, description="metres per depth unit")
    coeffs: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    @model_validator(mode="after")
    def _principal_point_inside(self) -> Intrinsics:
        if not (0 <= self.ppx < self.width and 0 <= self.ppy < self.height):
            raise ValueError(
                f"principal point ({self.ppx}, {self.ppy}) lies outside the "
                f"{self.width}x{self.height} image"
            )
        return self

    @classmethod
    def from_json(cls, path: str | Path) -> Intrinsics:
        """Read ``{"width", "height", "fx", "fy", "ppx", "ppy", "depth_scale"?, "coeffs"?}``."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError as exc:
            raise InputError(f"intrinsics file not found: {path}") from exc
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"intrinsics file {path} is not readable JSON: {exc}") from exc
        if not isinstance(data, dict):
            raise InputError(f"intrinsics file {path} must hold a JSON object")
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise InputError(f"intrinsics file {path}: {describe_validation(exc, 'file')}") from exc

    def to_json(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.model_dump(), indent=2) + "\n")

    @property
    def K(self) -> NDArray[np.float64]:
        """The 3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.ppx], [0.0, self.fy, self.ppy], [0.0, 0.0, 1.0]])

    @property
    def has_distortion(self) -> bool:
        return any(abs(c) > 0 for c in self.coeffs)

    def scaled(self, width: int, height: int) -> Intrinsics:
        """The same lens at another resolution (focal lengths and principal point scale)."""
        sx, sy = width / self.width, height / self.height
        return self.model_copy(
            update={
                "width": width,
                "height": height,
                "fx": self.fx * sx,
                "fy": self.fy * sy,
                "ppx": self.ppx * sx,
                "ppy": self.ppy * sy,
            }
        )

    def normalized(self, pixels: ArrayLike) -> NDArray[np.float64]:
        """Undistorted normalized image coordinates (x_n, y_n) for pixels of shape (N, 2)."""
        uv = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        if not self.has_distortion:
            return np.column_stack(
                ((uv[:, 0] - self.ppx) / self.fx, (uv[:, 1] - self.ppy) / self.fy)
            )
        import cv2

        pts = cv2.undistortPoints(uv.reshape(-1, 1, 2), self.K, np.asarray(self.coeffs))
        return np.asarray(pts, dtype=np.float64).reshape(-1, 2)

    def deproject(self, pixels: ArrayLike, depth_m: ArrayLike) -> NDArray[np.float64]:
        """Camera-frame points (N, 3) in metres for pixels (N, 2) at depths (N,) in metres."""
        xy = self.normalized(pixels)
        z = np.asarray(depth_m, dtype=np.float64).reshape(-1)
        if z.shape[0] != xy.shape[0]:
            raise ValueError("deproject needs one depth per pixel")
        return np.column_stack((xy[:, 0] * z, xy[:, 1] * z, z))

    def project(self, points_camera: ArrayLike) -> NDArray[np.float64]:
        """Pixels (N, 2) of camera-frame points (N, 3) with z > 0 (distortion applied)."""
        p = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
        if not self.has_distortion:
            return np.column_stack(
                (p[:, 0] / p[:, 2] * self.fx + self.ppx, p[:, 1] / p[:, 2] * self.fy + self.ppy)
            )
        import cv2

        uv, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), self.K, np.asarray(self.coeffs))
        return np.asarray(uv, dtype=np.float64).reshape(-1, 2)


def d435_640x480() -> Intrinsics:
    """Typical D435 depth intrinsics at 640x480 (REFERENCE.md): fx = fy ≈ 384, pp ≈ centre."""
    return Intrinsics(width=640, height=480, fx=384.0, fy=384.0, ppx=320.0, ppy=238.0)
