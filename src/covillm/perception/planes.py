"""Planes of the background: a table plane and a bin's walls, fitted by RANSAC and least
squares on a grid of sample pixels, and each pixel's height above them (the method is stated in
:mod:`covillm.perception.surface`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.errors import PerceptionError
from covillm.perception.ransac import (
    Points,
    best_hypothesis,
    candidates,
    draws,
    draws_needed,
    refine,
    refine_residual,
    score,
)

_SAMPLE_MAX = 3_000
"""About this many valid pixels, on a regular grid, are used to fit planes."""
HEIGHT_ROWS = 120
"""Rows per band of the plane height (a band's temporaries fit in the L2 cache)."""
_WALL_CANDIDATES = 32
"""Best-scoring RANSAC candidates examined for each further (wall) plane."""


@dataclass(frozen=True)
class Plane:
    """``normal · P + offset = 0`` in the camera frame (m), ``normal`` unit, toward the camera."""

    normal: tuple[float, float, float]
    offset: float
    support: float
    """Fraction of the valid pixels within ``plane_inlier_m`` of this plane."""
    bowl: tuple[float, ...] = ()
    """Quadratic correction ``b(x_n, y_n) = b0 + b1·x + b2·y + b3·x² + b4·x·y + b5·y²`` (m)
    subtracted from the height (empty = none): the slow bend of a real table or of the sensor."""

    def height_m(
        self, depth: NDArray[Any], xn: NDArray[Any], yn: NDArray[Any], depth_scale: float = 1.0
    ) -> NDArray[np.floating]:
        """Signed height above the plane of pixels at normalized coordinates ``(x_n, y_n)``,
        ``D·(a·x_n + b·y_n + c) + offset − bowl(x_n, y_n)`` with ``D = depth·depth_scale``
        (``depth`` in metres, or raw sensor units with their scale), in float32 for integer or
        float32 ``depth`` and float64 for float64 ``depth``. ``x_n``, ``y_n`` may be a row
        (1, W) and a column (H, 1) (:func:`ray_axes`): two full-image temporaries in all."""
        dtype = np.result_type(depth.dtype, np.float32)
        if dtype.kind != "f":
            dtype = np.dtype(np.float32)
        x, y = xn.astype(dtype, copy=False), yn.astype(dtype, copy=False)
        if x.ndim == 2 and x.shape[0] == 1 and y.ndim == 2 and y.shape[1] == 1:
            return self._height_separable(depth, x[0], y[:, 0], depth_scale)
        t = dtype.type
        a, b, c = (t(v * depth_scale) for v in self.normal)
        h = np.add(a * x + c, b * y, dtype=dtype)  # D's factor, broadcast to the image
        h *= depth
        k = [t(v) for v in (self.bowl or (0.0,) * 6)]
        rest = np.add((t(self.offset) - k[0]) - x * (k[1] + k[3] * x), -y * (k[2] + k[5] * y))
        h += rest
        if k[4] != 0:
            np.multiply(k[4] * x, y, out=rest)
            h -= rest
        return h

    def _height_separable(
        self,
        depth: NDArray[Any],
        x: NDArray[np.floating],
        y: NDArray[np.floating],
        scale: float,
        valid: NDArray[np.bool_] | None = None,
        above: tuple[float, NDArray[np.uint8]] | None = None,
    ) -> NDArray[np.floating]:
        """:meth:`height_m` for ``x_n`` of the column only (W,) and ``y_n`` of the row only
        (H,). Both image-sized terms are sums of products of a row and a column function, so
        each is one rank-2 or rank-3 matrix product (H, k) @ (k, W):

            F = [y, 1] @ [b, a·x + c]ᵀ                              (D's factor, ×scale)
            R = [1, y, −b2·y − b5·y²] @ [offset − b0 − b1·x − b3·x², −b4·x, 1]ᵀ

        and the height is ``F·depth + R``, computed in bands of ``HEIGHT_ROWS`` rows that stay
        in the cache (NaN where ``valid``, if given, is false; ``above``, ``(h, out)``: ``out``
        gets ``height > h`` as 0/255 band by band)."""
        dtype = x.dtype
        a, b, c = (v * scale for v in self.normal)
        k = self.bowl or (0.0,) * 6
        # the factors filled row by row (the same float32 values as stacking them, fewer copies)
        factor_rows = np.empty((len(y), 2), dtype=dtype)
        factor_rows[:, 0], factor_rows[:, 1] = y, 1
        factor_cols = np.empty((2, len(x)), dtype=dtype)
        factor_cols[0], factor_cols[1] = b, a * x + c
        rest_rows = np.empty((len(y), 3), dtype=dtype)
        rest_rows[:, 0], rest_rows[:, 1], rest_rows[:, 2] = 1, y, -(k[2] + k[5] * y) * y
        rest_cols = np.empty((3, len(x)), dtype=dtype)
        rest_cols[0], rest_cols[1] = (self.offset - k[0]) - (k[1] + k[3] * x) * x, -k[4] * x
        rest_cols[2] = 1
        height = np.empty((len(y), len(x)), dtype=dtype)
        rest = np.empty((min(HEIGHT_ROWS, len(y)), len(x)), dtype=dtype)  # one band's R
        for r in range(0, len(y), HEIGHT_ROWS):
            band = height[r : r + HEIGHT_ROWS]
            np.matmul(factor_rows[r : r + HEIGHT_ROWS], factor_cols, out=band)
            band *= depth[r : r + HEIGHT_ROWS]
            band += np.matmul(rest_rows[r : r + HEIGHT_ROWS], rest_cols, out=rest[: len(band)])
            if valid is not None:
                mark_invalid(band, valid[r : r + HEIGHT_ROWS])
            if above is not None:  # height > h, while the band is in the cache
                cv2.compare(  # type: ignore[call-overload]
                    band, above[0], cv2.CMP_GT, dst=above[1][r : r + HEIGHT_ROWS]
                )
        return height

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        return (*self.normal, self.offset)

    @property
    def tilt_rad(self) -> float:
        """Angle between the plane's normal and the optical axis."""
        return float(np.arccos(min(1.0, abs(self.normal[2]))))


def _fit_bowl(
    A: NDArray[np.float64],
    h: NDArray[np.float64],
    tol: float,
    keep: NDArray[np.bool_] | None = None,
) -> tuple[float, ...]:
    """Least-squares quadratic through the table's residual heights ``h`` at sample points with
    basis columns ``A = [1, x, y, x², x·y, y²]`` (6, N) (:func:`_sample`), inliers re-selected
    twice; ``keep``, the first inliers ``|h| < tol``, is computed unless given."""
    if keep is None:
        keep = np.abs(h) < tol
    coef: NDArray[np.float64] = np.zeros(6)
    last: NDArray[np.bool_] | None = None
    for _ in range(3):
        if np.count_nonzero(keep) < 6 or (last is not None and np.array_equal(keep, last)):
            break  # (the same inliers would give the same fit)
        last = keep
        Ak, hk = A.compress(keep, axis=1), h.compress(keep)
        # the normal equations (Aᵀ A) b = Aᵀ h: a 6x6 LU solve instead of an N x 6 SVD
        ok, sol = cv2.solve(Ak @ Ak.T, (Ak @ hk)[:, None], flags=cv2.DECOMP_LU)
        if ok:
            coef = sol[:, 0]
        else:
            coef = np.asarray(np.linalg.lstsq(Ak.T, hk, rcond=None)[0], dtype=np.float64)
        keep = np.abs(h - coef @ A) < tol
    return tuple(float(v) for v in coef)


@lru_cache(maxsize=4)
def pixel_rays(intrinsics: Intrinsics) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Normalized image coordinates ``(x_n, y_n)`` of every pixel centre, each of shape (H, W)
    (cached per intrinsics, read-only)."""
    v, u = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width]
    xy = intrinsics.normalized(np.column_stack((u.ravel(), v.ravel())))
    shape = (intrinsics.height, intrinsics.width)
    xn, yn = xy[:, 0].reshape(shape), xy[:, 1].reshape(shape)
    xn.flags.writeable = yn.flags.writeable = False
    return xn, yn


@lru_cache(maxsize=4)
def ray_axes(intrinsics: Intrinsics) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """``(x_n, y_n)`` in float32, broadcastable to (H, W): without lens distortion ``x_n``
    depends on the column only and ``y_n`` on the row only, so a row (1, W) and a column
    (H, 1); with distortion the full :func:`pixel_rays` grids."""
    if intrinsics.has_distortion:
        xn, yn = (r.astype(np.float32) for r in pixel_rays(intrinsics))
    else:
        xn = ((np.arange(intrinsics.width) - intrinsics.ppx) / intrinsics.fx)[None, :]
        yn = ((np.arange(intrinsics.height) - intrinsics.ppy) / intrinsics.fy)[:, None]
        xn, yn = xn.astype(np.float32), yn.astype(np.float32)
    xn.flags.writeable = yn.flags.writeable = False
    return xn, yn


@lru_cache(maxsize=4)
def _nan_image(shape: tuple[int, int], dtype: np.dtype[Any]) -> NDArray[np.floating]:
    image = np.full(shape, np.nan, dtype=dtype)
    image.flags.writeable = False
    return image


def mark_invalid(height_m: NDArray[np.floating], valid: NDArray[np.bool_]) -> None:
    """Set ``height_m`` to NaN, in place, wherever ``valid`` is false (one masked copy)."""
    invalid = cv2.compare(valid.view(np.uint8), 0, cv2.CMP_EQ)  # type: ignore[call-overload]
    shape = (height_m.shape[0], height_m.shape[1])
    cv2.copyTo(_nan_image(shape, height_m.dtype), invalid, height_m)


@lru_cache(maxsize=8)
def _sample_grid(
    intrinsics: Intrinsics, step: int
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Bowl basis ``[1, x_n, y_n, x_n², x_n·y_n, y_n²]`` (6, h·w) and flat pixel indices (h·w,)
    of the pixels in every ``step``-th row and column from ``step // 2``, in reading order
    (cached, read-only)."""
    o = step // 2
    v, u = np.mgrid[o : intrinsics.height : step, o : intrinsics.width : step]
    if intrinsics.has_distortion:
        xn, yn = pixel_rays(intrinsics)
        x, y = xn[v, u], yn[v, u]
    else:
        x, y = (u - intrinsics.ppx) / intrinsics.fx, (v - intrinsics.ppy) / intrinsics.fy
    basis = np.stack((np.ones_like(x), x, y, x**2, x * y, y**2)).reshape(6, -1)
    idx = (v * intrinsics.width + u).ravel()
    basis.flags.writeable = idx.flags.writeable = False
    return basis, idx


def _sample(
    valid: NDArray[np.bool_], intrinsics: Intrinsics, n_valid: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Bowl basis columns ``[1, x_n, y_n, x_n², x_n·y_n, y_n²]`` (6, N) and flat indices (N,)
    of the valid pixels on a regular grid of every ``s``-th row and column, ``s`` chosen for
    about ``_SAMPLE_MAX`` of them (``n_valid``: the number of valid pixels, counted unless
    given)."""
    if n_valid is None:
        n_valid = int(np.count_nonzero(valid))
    step = max(1, int(np.sqrt(n_valid / _SAMPLE_MAX)))
    o = step // 2
    basis, idx = _sample_grid(intrinsics, step)
    on = np.flatnonzero(valid[o::step, o::step])
    return basis.take(on, axis=1), idx.take(on)


def _wall(
    rest: Points,
    n_valid: int,
    table: Callable[[], Points],
    normals: list[NDArray[np.float64]],
    settings: LocalizationSettings,
    u: NDArray[np.float64],
) -> tuple[NDArray[np.float64], float] | None:
    """The best further plane through the unexplained sample points ``rest``: holding at least
    ``plane_min_support`` of the ``n_valid`` sample points, tilted ``plane_min_angle`` from
    every accepted plane, and with the table's inliers (``table()``, gathered only when a
    candidate gets that far) in front of it. The
    candidates are the ``_WALL_CANDIDATES`` best RANSAC planes (draws ``u``) among those already
    tilted ``plane_min_angle`` from every accepted plane, best first: a candidate as flat as an
    accepted plane (a platform's top, a box lying flat) is never a wall, so those are dropped
    before any is scored (a platform's top fills most of the draws) or refined."""
    tol = settings.plane_inlier_m
    # a wall holds at least s = plane_min_support · n_valid of the rest's points: k draws miss
    # every triple of such a wall with probability at most (1 − s³)^k, so no more are drawn
    # than ransac.draws_needed(s) (CONFIDENCE); a small rest (a platform's top and its parts)
    # needs fewer than the plane_iterations a large one (a tray's walls and floor) gets
    s_min = settings.plane_min_support * n_valid / max(rest.shape[1], 1)
    k = int(min(len(u), np.ceil(draws_needed(s_min))))
    n_cand, c_cand = candidates(rest, u[:k])
    cos_min = np.cos(settings.plane_min_angle)
    tilted = np.flatnonzero(np.all(np.abs(n_cand @ np.array(normals).T) <= cos_min, axis=1))
    if len(tilted) == 0:
        return None
    n_cand, c_cand = n_cand[tilted], c_cand[tilted]
    ranked = score(rest, n_cand, c_cand, tol)
    for k in np.argsort(-ranked, kind="stable")[:_WALL_CANDIDATES]:
        n, c = n_cand[k], c_cand[k]
        share = np.count_nonzero(np.abs(n @ rest + c) < tol) / n_valid
        if share < settings.plane_min_support:
            break
        n, c = refine(rest, n, float(c), tol)
        cos = np.abs(np.array(normals) @ n)
        if np.any(cos > cos_min):
            continue
        if np.mean(n @ table() + c < -tol) > 0.01:
            continue
        return n, c
    return None


def fit_planes(
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    intrinsics: Intrinsics,
    d_s: float,
    settings: LocalizationSettings,
    depth_scale: float = 1.0,
    n_valid: int | None = None,
) -> tuple[Plane, ...]:
    basis, idx = _sample(valid, intrinsics, n_valid)
    z = np.multiply(depth.ravel().take(idx), depth_scale, dtype=np.float64)
    pts: Points = np.empty((3, len(z)))  # (x_n·D, y_n·D, D) as rows
    np.multiply(basis[1:3], z, out=pts[:2])
    pts[2] = z
    n_pts = pts.shape[1]
    tol = settings.plane_inlier_m
    seeds = pts.compress(np.abs(z - d_s) < settings.plane_seed_band_m, axis=1)
    if seeds.shape[1] < 3 or n_pts < 3:
        raise PerceptionError("too few valid depth pixels near the surface to fit a plane")
    u = draws(settings.plane_max_count, settings.plane_iterations)

    best = best_hypothesis(seeds, pts, u[0], tol)  # the first of the best, stopping early
    if best is None:
        raise PerceptionError("the valid depth pixels are collinear; no plane can be fitted")
    n0, c0, r0 = refine_residual(pts, best[0], best[1], tol)
    normals, offsets = [n0], [c0]
    residuals = [r0]  # the sample's signed height above each accepted plane
    table_pts: list[Points] = []  # the first plane's inliers, gathered when a wall needs them

    def table() -> Points:
        if not table_pts:
            table_pts.append(pts.compress(np.abs(residuals[0]) < tol, axis=1))
        return table_pts[0]

    while len(normals) < settings.plane_max_count:
        heights = residuals[0] if len(residuals) == 1 else np.minimum.reduce(residuals)
        unexplained = heights > tol
        if np.count_nonzero(unexplained) < settings.plane_min_support * n_pts:
            break
        rest = pts.compress(unexplained, axis=1)
        wall = _wall(rest, n_pts, table, normals, settings, u[len(normals)])
        if wall is None:
            break
        normals.append(wall[0])
        offsets.append(wall[1])
        residuals.append(wall[0] @ pts + wall[1])

    order = sorted(range(len(normals)), key=lambda k: -abs(normals[k][2]))  # the floor first
    planes: list[Plane] = []
    for k in order:
        inliers = np.abs(residuals[k]) < tol
        support = np.count_nonzero(inliers) / n_pts
        normal = (float(normals[k][0]), float(normals[k][1]), float(normals[k][2]))
        first = settings.plane_bowl and not planes
        bowl = _fit_bowl(basis, residuals[k], tol, inliers) if first else ()
        planes.append(Plane(normal, float(offsets[k]), support, bowl))
    return tuple(planes)
