"""Small analytic depth frames for the support and shape-split tests: a level table 0.40 m below
a 640x480 D435, raised blocks, trays and discs drawn in pixels, light noise, 1 mm units."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from covillm.camera.base import DepthFrame
from covillm.geometry.intrinsics import d435_640x480

TABLE_M = 0.40


class Canvas:
    def __init__(self, seed: int = 0, tilt_deg: float = 0.0) -> None:
        self.K = d435_640x480()
        self.rng = np.random.default_rng(seed)
        v, u = np.mgrid[0 : self.K.height, 0 : self.K.width].astype(float)
        self.u, self.v = u, v
        self.z = TABLE_M + np.tan(np.radians(tilt_deg)) * (v - self.K.ppy) / self.K.fy * TABLE_M

    def block(self, box: tuple[int, int, int, int], height: float,
              tilt_deg: float = 0.0) -> None:
        """A flat box top ``height`` above the table over ``x0, y0, x1, y1`` (px), optionally
        tilted along the image rows."""
        x0, y0, x1, y1 = box
        sl = np.s_[y0:y1, x0:x1]
        slope = np.tan(np.radians(tilt_deg)) * (self.u[sl] - (x0 + x1) / 2) / self.K.fx * TABLE_M
        self.z[sl] = TABLE_M - height + slope

    def ring(self, box: tuple[int, int, int, int], wall_px: int, height: float,
             floor: float) -> None:
        """A tray: floor ``floor`` thick, walls ``wall_px`` wide and ``height`` tall."""
        x0, y0, x1, y1 = box
        self.z[y0:y1, x0:x1] = TABLE_M - height
        self.z[y0 + wall_px : y1 - wall_px, x0 + wall_px : x1 - wall_px] = TABLE_M - floor

    def disc(self, centre: tuple[float, float], r_px: float, top: float,
             hole_px: float = 0.0) -> None:
        """A disc whose top stands ``top`` above whatever is under its centre now."""
        cu, cv = centre
        base = self.z[int(cv), int(cu)]
        d2 = (self.u - cu) ** 2 + (self.v - cv) ** 2
        on = (d2 <= r_px**2) & (d2 >= hole_px**2)
        self.z[on] = base - top

    def frame(self, noise_m: float = 0.0004) -> DepthFrame:
        z = self.z + self.rng.normal(0.0, noise_m, self.z.shape)
        raw: NDArray[np.uint16] = np.round(z / self.K.depth_scale).astype(np.uint16)
        return DepthFrame(depth=raw, intrinsics=self.K)
