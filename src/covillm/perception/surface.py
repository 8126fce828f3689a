"""The background surface the parts lie on, and each pixel's height above it.

Two models behind one interface, :func:`fit_surface` → :class:`Surface` with ``height_m``:

``mode`` — the paper's constant surface. ``d_s`` is the histogram mode of the valid depths
(bins of ``bin_width`` on ``(d_min, d_max)``) and the height of a pixel is ``d_s − D``, so that
``height > h_m`` is exactly the paper's ``D < t_obj = d_s − h_m``.

``plane`` — a table plane fitted in camera coordinates. The valid pixels on a regular grid (every
``s``-th row and column, about ``_SAMPLE_MAX`` of them) are deprojected, ``P = (x_n·D, y_n·D, D)``.
A plane is ``n·P + c = 0`` with unit ``n`` oriented toward the camera (``c > 0``), so ``n·P + c`` is
the signed height of ``P`` above it. The first plane is found by RANSAC on triples drawn from pixels
within ``plane_seed_band_m`` of ``d_s`` and ranked by inliers (``|n·P + c| < plane_inlier_m``) on
every k-th sample point (all hypotheses at once), then refined by least squares on all sample points
(smallest eigenvector of the inliers' scatter matrix, up to three rounds; a round whose inliers
repeat the last ones ends it). Beyond a table, the walls of a bin are planes too: up to
``plane_max_count − 1`` further planes are taken from the pixels no accepted plane explains, each
kept only if it holds at least ``plane_min_support`` of the valid pixels, is tilted at least
``plane_min_angle`` from every accepted plane (a box lying flat is never background) and leaves the
first plane's inliers in front of it. The planes are then listed floor first: the one facing the
camera most squarely. A pixel's height is the minimum over the planes: inside a bin (a convex
hollow) that is the height above the nearest wall or floor. With ``plane_bowl`` the table's residual
heights (inliers only) get a least-squares quadratic in ``(x_n, y_n)``, subtracted from its height:
real tables sag and the D435's depth bends by a few millimetres toward the image edges, which a
plane alone leaves as ±5 mm of false height.

Cost (per 640x480 frame, ``bench/localize.py``): the fit touches only the few thousand sample
points (their rays and bowl basis cached per intrinsics, the RANSAC triples drawn once from the
fixed seed, :mod:`covillm.perception.planes`); the full-image work is the height, computed in
float32 as two small matrix products and one multiply-add per band of rows that stays in the
cache, with NaN marked in the same band, and the histogram, counted on the raw uint16 image
(:func:`covillm.perception.histogram.histogram_mode_raw`, bit for bit the float histogram).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.histogram import histogram_mode
from covillm.perception.planes import HEIGHT_ROWS, Plane, fit_planes, mark_invalid, ray_axes


@dataclass(frozen=True)
class Surface:
    """A fitted background: ``kind``, the histogram-mode depth ``d_s`` and the planes if any."""

    kind: Literal["mode", "plane"]
    depth_m: float
    planes: tuple[Plane, ...] = ()

    def height_m(
        self,
        depth: NDArray[Any],
        intrinsics: Intrinsics,
        depth_scale: float = 1.0,
        valid: NDArray[np.bool_] | None = None,
        above: tuple[float, NDArray[np.uint8]] | None = None,
    ) -> NDArray[np.floating]:
        """Height of every pixel above the surface (m), ``D = depth·depth_scale`` (metres, or raw
        units with their scale); meaningless where the depth is invalid, and NaN there when
        ``valid`` is given (marked band by band, while the band is in the cache). ``above``,
        ``(h, out)``: ``out`` (uint8, the image's shape) also gets ``height > h`` as 0/255,
        for a single plane band by band while the band is in the cache (NaN compares false).

        ``mode``: ``d_s − D`` in float64, so that ``height > h_m`` is the paper's
        ``D < d_s − h_m`` exactly. ``plane``: float32 (its rounding, ~10⁻⁷ m, is far below the
        depth noise, and the planes' heights are no quantized levels)."""
        if self.kind == "mode":  # d_s + depth·(−scale), bit for bit d_s − D; in bands (cache)
            out = np.empty(depth.shape, dtype=np.float64)
            for r in range(0, depth.shape[0], HEIGHT_ROWS):
                band = out[r : r + HEIGHT_ROWS]
                np.multiply(depth[r : r + HEIGHT_ROWS], -depth_scale, out=band)
                band += self.depth_m
                if valid is not None:
                    mark_invalid(band, valid[r : r + HEIGHT_ROWS])
            _compare_above(out, above)
            return out
        if depth.dtype == np.float64:
            depth = depth.astype(np.float32)
        xn, yn = ray_axes(intrinsics)
        if len(self.planes) == 1 and xn.shape[0] == 1 and yn.shape[1] == 1:
            return self.planes[0]._height_separable(
                depth, xn[0], yn[:, 0], depth_scale, valid, above
            )
        height = self.planes[0].height_m(depth, xn, yn, depth_scale)
        for plane in self.planes[1:]:
            np.minimum(height, plane.height_m(depth, xn, yn, depth_scale), out=height)
        if valid is not None:
            mark_invalid(height, valid)
        _compare_above(height, above)
        return height


    def raw_above(
        self, raw: NDArray[np.uint16], depth_scale: float, h_m: float
    ) -> NDArray[np.uint8] | None:
        """``mode``: ``height_m > h_m`` as a 0/255 image, straight from the raw image, bit for
        bit: the float64 height ``d_s + r·(−scale)`` falls with the raw value ``r``, so it
        exceeds ``h_m`` exactly below the first raw value where it does not (one uint16
        comparison instead of one on the float64 heights). ``None`` for the planes."""
        if self.kind != "mode":
            return None

        def height(r: int) -> float:
            return self.depth_m + r * -depth_scale  # as height_m computes it, in float64

        r = min(max(int((self.depth_m - h_m) / depth_scale), 0), 65536)
        while r > 0 and height(r - 1) <= h_m:
            r -= 1
        while r <= 65535 and height(r) > h_m:
            r += 1
        if r > 65535:  # every raw value is above
            return np.full(raw.shape, 255, dtype=np.uint8)
        return np.asarray(cv2.compare(raw, r, cv2.CMP_LT), dtype=np.uint8)  # type: ignore[call-overload]


def _compare_above(
    height: NDArray[np.floating], above: tuple[float, NDArray[np.uint8]] | None
) -> None:
    """``above[1] = 255·(height > above[0])`` (nothing when ``above`` is None)."""
    if above is not None:
        cv2.compare(height, above[0], cv2.CMP_GT, dst=above[1])  # type: ignore[call-overload]


def fit_surface(
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    intrinsics: Intrinsics,
    settings: LocalizationSettings,
    d_s: float | None = None,
    depth_scale: float = 1.0,
    n_valid: int | None = None,
) -> Surface:
    """Fit the model ``settings.surface`` to the valid pixels of a depth image, ``D =
    depth·depth_scale`` (metres, or raw units with their scale); ``d_s``, the histogram mode of
    the valid depths, and ``n_valid``, their number, are computed unless given."""
    if d_s is None:
        d_s = histogram_mode(np.multiply(depth[valid], depth_scale, dtype=np.float64), settings)
    if settings.surface == "mode":
        return Surface("mode", d_s)
    planes = fit_planes(depth, valid, intrinsics, d_s, settings, depth_scale, n_valid)
    return Surface("plane", d_s, planes)
