"""Planes of the background: a table plane and a bin's walls, fitted by RANSAC and least
squares on a grid of sample pixels, and each pixel's height above them (the method is stated in
:mod:`covillm.perception.surface`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.errors import PerceptionError

_SAMPLE_MAX = 3_000
"""About this many valid pixels, on a regular grid, are used to fit planes."""
_SCORE_MAX = 300
"""RANSAC hypotheses are ranked on at most this many of them (every k-th)."""
_RANSAC_SEED = 0
"""Fixed RNG seed: the same frame always gives the same planes."""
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
    ) -> NDArray[np.floating]:
        """:meth:`height_m` for ``x_n`` of the column only (W,) and ``y_n`` of the row only
        (H,). Both image-sized terms are sums of products of a row and a column function, so
        each is one rank-2 or rank-3 matrix product (H, k) @ (k, W):

            F = [y, 1] @ [b, a·x + c]ᵀ                              (D's factor, ×scale)
            R = [1, y, −b2·y − b5·y²] @ [offset − b0 − b1·x − b3·x², −b4·x, 1]ᵀ

        and the height is ``F·depth + R``, computed in bands of ``HEIGHT_ROWS`` rows that stay
        in the cache (NaN where ``valid``, if given, is false)."""
        dtype = x.dtype
        a, b, c = (v * scale for v in self.normal)
        k = self.bowl or (0.0,) * 6
        one_y, one_x = np.ones_like(y), np.ones_like(x)
        factor_rows = np.column_stack((y, one_y))
        factor_cols = np.vstack((b * one_x, a * x + c)).astype(dtype)
        rest_rows = np.column_stack((one_y, y, -(k[2] + k[5] * y) * y)).astype(dtype)
        rest_cols = np.vstack(((self.offset - k[0]) - (k[1] + k[3] * x) * x, -k[4] * x, one_x))
        rest_cols = rest_cols.astype(dtype)
        height = np.empty((len(y), len(x)), dtype=dtype)
        rest = np.empty((min(HEIGHT_ROWS, len(y)), len(x)), dtype=dtype)  # one band's R
        for r in range(0, len(y), HEIGHT_ROWS):
            band = height[r : r + HEIGHT_ROWS]
            np.matmul(factor_rows[r : r + HEIGHT_ROWS], factor_cols, out=band)
            band *= depth[r : r + HEIGHT_ROWS]
            band += np.matmul(rest_rows[r : r + HEIGHT_ROWS], rest_cols, out=rest[: len(band)])
            if valid is not None:
                mark_invalid(band, valid[r : r + HEIGHT_ROWS])
        return height

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        return (*self.normal, self.offset)

    @property
    def tilt_rad(self) -> float:
        """Angle between the plane's normal and the optical axis."""
        return float(np.arccos(min(1.0, abs(self.normal[2]))))


def _fit_bowl(A: NDArray[np.float64], h: NDArray[np.float64], tol: float) -> tuple[float, ...]:
    """Least-squares quadratic through the table's residual heights ``h`` at sample points with
    basis rows ``A = [1, x, y, x², x·y, y²]`` (:func:`_sample`), inliers re-selected twice."""
    keep = np.abs(h) < tol
    coef: NDArray[np.float64] = np.zeros(6)
    last: NDArray[np.bool_] | None = None
    for _ in range(3):
        if np.count_nonzero(keep) < 6 or (last is not None and not np.any(keep ^ last)):
            break  # (the same inliers would give the same fit)
        last = keep
        Ak, hk = A.compress(keep, axis=0), h.compress(keep)
        # the normal equations (Aᵀ A) b = Aᵀ h: a 6x6 LU solve instead of an N x 6 SVD
        ok, sol = cv2.solve(Ak.T @ Ak, (Ak.T @ hk)[:, None], flags=cv2.DECOMP_LU)
        if ok:
            coef = sol[:, 0]
        else:
            coef = np.asarray(np.linalg.lstsq(Ak, hk, rcond=None)[0], dtype=np.float64)
        keep = np.abs(h - A @ coef) < tol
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


def _plane_through(
    p: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Planes through point triples ``p`` (K, 3, 3): unit normals ``n = e1 × e2 / |e1 × e2|``
    (``e1 = p1 − p0``, ``e2 = p2 − p0``) and offsets ``c = −n·p0``, oriented so that ``c ≥ 0``;
    degenerate triples (``|e1 × e2| < 10⁻¹²``) are left out."""
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    n = np.empty_like(e1)
    n[:, 0] = e1[:, 1] * e2[:, 2] - e1[:, 2] * e2[:, 1]
    n[:, 1] = e1[:, 2] * e2[:, 0] - e1[:, 0] * e2[:, 2]
    n[:, 2] = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    norm = np.sqrt(np.add.reduce(n * n, axis=1))
    ok = norm >= 1e-12
    n, p0 = n[ok] / norm[ok, None], p[ok, 0]
    c = -np.add.reduce(n * p0, axis=1)
    sign = np.where(c < 0, -1.0, 1.0)
    n *= sign[:, None]
    c *= sign
    return n, c


def _smallest_eigenvector(S: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit eigenvector of the symmetric 3x3 ``S`` with the smallest eigenvalue."""
    ok, _, vectors = cv2.eigen(S)  # eigenvalues descending, eigenvectors as rows
    if ok:
        return np.asarray(vectors[2], dtype=np.float64)
    return np.asarray(np.linalg.eigh(S)[1][:, 0], dtype=np.float64)


def _refine(
    pts: NDArray[np.float64], n: NDArray[np.float64], c: float, tol: float
) -> tuple[NDArray[np.float64], float]:
    """Least-squares plane of the inliers, three rounds of re-selecting them: the normal is the
    eigenvector of the inliers' 3x3 scatter matrix with the smallest eigenvalue (what the SVD of
    the centred inliers gives, without the N x 3 decomposition)."""
    last: NDArray[np.bool_] | None = None
    for _ in range(3):
        sel = np.abs(pts @ n + c) < tol
        if last is not None and not np.any(sel ^ last):
            break  # the same inliers give the same plane: the remaining rounds change nothing
        last = sel
        inl = pts.compress(sel, axis=0)
        if len(inl) < 3:
            break
        centre = np.add.reduce(inl, axis=0) / len(inl)
        d = inl - centre
        n = _smallest_eigenvector(d.T @ d)
        c = -float(n @ centre)
        if c < 0:
            n, c = -n, -c
    return n, c


@lru_cache(maxsize=8)
def _draws(calls: int, iterations: int) -> NDArray[np.float64]:
    """Uniform numbers in [0, 1), (calls, iterations, 3), drawn once from the fixed seed: the
    ``j``-th RANSAC of a frame takes the point ``⌊u·N⌋`` of its pool of ``N`` for each ``u`` of
    block ``j`` (read-only)."""
    u = np.random.default_rng(_RANSAC_SEED).random((calls, iterations, 3))
    u.flags.writeable = False
    return u


def _ransac(
    pts: NDArray[np.float64], pool: NDArray[np.float64], tol: float, u: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.intp]]:
    """Candidate planes through triples of ``pool`` (indices ``⌊u·N⌋``, ``u`` (K, 3) from
    :func:`_draws`) and their inlier counts over ``pts`` (every hypothesis scored at once on a
    regular subset of at most ``_SCORE_MAX`` points)."""
    pick = (u * len(pool)).astype(np.intp)
    np.minimum(pick, len(pool) - 1, out=pick)
    n, c = _plane_through(pool[pick])
    sub = pts[:: max(1, len(pts) // _SCORE_MAX)]
    r = n @ sub.T  # (K, ≤ 2·_SCORE_MAX) residuals, small enough to stay in the cache
    r += c[:, None]
    score = np.add.reduce(np.abs(r, out=r) < tol, axis=1, dtype=np.intp)
    return n, c, score


def fit_plane(
    pts: NDArray[np.float64], tol: float, iterations: int
) -> tuple[NDArray[np.float64], float] | None:
    """One plane ``n·P + c = 0`` (``c ≥ 0``) through ``pts`` (N, 3): the best of ``iterations``
    RANSAC triples (the fixed draws of :func:`_draws`, scored at once on a regular subset), refined
    by least squares on its inliers (:func:`_refine`); None when every triple is degenerate. The
    table's own fit, for any other flat region (a support's top)."""
    if len(pts) < 3:
        return None
    n, c, score = _ransac(pts, pts, tol, _draws(1, iterations)[0])
    if len(n) == 0:
        return None
    best = int(np.argmax(score))
    return _refine(pts, n[best], float(c[best]), tol)


@lru_cache(maxsize=8)
def _sample_grid(
    intrinsics: Intrinsics, step: int
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Bowl basis ``[1, x_n, y_n, x_n², x_n·y_n, y_n²]`` (h, w, 6) and flat pixel indices (h, w)
    of the pixels in every ``step``-th row and column from ``step // 2`` (cached, read-only)."""
    o = step // 2
    v, u = np.mgrid[o : intrinsics.height : step, o : intrinsics.width : step]
    if intrinsics.has_distortion:
        xn, yn = pixel_rays(intrinsics)
        x, y = xn[v, u], yn[v, u]
    else:
        x, y = (u - intrinsics.ppx) / intrinsics.fx, (v - intrinsics.ppy) / intrinsics.fy
    basis = np.stack((np.ones_like(x), x, y, x**2, x * y, y**2), axis=-1)
    idx = v * intrinsics.width + u
    basis.flags.writeable = idx.flags.writeable = False
    return basis, idx


def _sample(
    valid: NDArray[np.bool_], intrinsics: Intrinsics, n_valid: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """Bowl basis rows ``[1, x_n, y_n, x_n², x_n·y_n, y_n²]`` (N, 6) and flat indices (N,) of
    the valid pixels on a regular grid of every ``s``-th row and column, ``s`` chosen for about
    ``_SAMPLE_MAX`` of them (``n_valid``: the number of valid pixels, counted unless given)."""
    if n_valid is None:
        n_valid = int(np.count_nonzero(valid))
    step = max(1, int(np.sqrt(n_valid / _SAMPLE_MAX)))
    o = step // 2
    basis, idx = _sample_grid(intrinsics, step)
    on = valid[o::step, o::step]
    return basis[on], idx[on]


def _wall(
    rest: NDArray[np.float64],
    n_valid: int,
    table: NDArray[np.float64],
    normals: list[NDArray[np.float64]],
    settings: LocalizationSettings,
    u: NDArray[np.float64],
) -> tuple[NDArray[np.float64], float] | None:
    """The best further plane through the unexplained sample points ``rest``: holding at least
    ``plane_min_support`` of the ``n_valid`` sample points, tilted ``plane_min_angle`` from
    every accepted plane, and with the table's inliers (``table``) in front of it. The
    candidates are the ``_WALL_CANDIDATES`` best RANSAC planes (draws ``u``) among those already
    tilted ``plane_min_angle`` from every accepted plane, best first (a large flat platform's
    top would otherwise fill the list, each refined and then rejected)."""
    tol = settings.plane_inlier_m
    n_cand, c_cand, score = _ransac(rest, rest, tol, u)
    # A candidate as flat as an accepted plane (a platform's top, a box lying flat) is never a
    # wall: those are dropped before any is counted or refined, all at once.
    cos_min = np.cos(settings.plane_min_angle)
    tilted = np.all(np.abs(n_cand @ np.array(normals).T) <= cos_min, axis=1)
    score = np.where(tilted, score, -1)
    for k in np.argsort(-score, kind="stable")[:_WALL_CANDIDATES]:
        if score[k] < 0:
            break
        n, c = n_cand[k], c_cand[k]
        share = np.count_nonzero(np.abs(rest @ n + c) < tol) / n_valid
        if share < settings.plane_min_support:
            break
        n, c = _refine(rest, n, float(c), tol)
        cos = np.abs(np.array(normals) @ n)
        if np.any(cos > np.cos(settings.plane_min_angle)):
            continue
        if np.mean(table @ n + c < -tol) > 0.01:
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
    z = np.multiply(depth.ravel()[idx], depth_scale, dtype=np.float64)
    pts = basis[:, [1, 2, 0]] * z[:, None]  # (x_n·D, y_n·D, 1·D)
    tol = settings.plane_inlier_m
    seeds = pts.compress(np.abs(z - d_s) < settings.plane_seed_band_m, axis=0)
    if len(seeds) < 3 or len(pts) < 3:
        raise PerceptionError("too few valid depth pixels near the surface to fit a plane")
    draws = _draws(settings.plane_max_count, settings.plane_iterations)

    n_cand, c_cand, score = _ransac(pts, seeds, tol, draws[0])
    if len(n_cand) == 0:
        raise PerceptionError("the valid depth pixels are collinear; no plane can be fitted")
    best = int(np.argmax(score))  # the first of the best, as a stable sort would rank them
    n0, c0 = _refine(pts, n_cand[best], float(c_cand[best]), tol)
    normals, offsets = [n0], [c0]
    residuals = [pts @ n0 + c0]  # the sample's signed height above each accepted plane
    table: NDArray[np.float64] | None = None  # the first plane's inliers, when walls are tried

    while len(normals) < settings.plane_max_count:
        heights = residuals[0] if len(residuals) == 1 else np.minimum.reduce(residuals)
        unexplained = heights > tol
        if np.count_nonzero(unexplained) < settings.plane_min_support * len(pts):
            break
        rest = pts.compress(unexplained, axis=0)
        if table is None:
            table = pts.compress(np.abs(residuals[0]) < tol, axis=0)
        wall = _wall(rest, len(pts), table, normals, settings, draws[len(normals)])
        if wall is None:
            break
        normals.append(wall[0])
        offsets.append(wall[1])
        residuals.append(pts @ wall[0] + wall[1])

    order = sorted(range(len(normals)), key=lambda k: -abs(normals[k][2]))  # the floor first
    planes: list[Plane] = []
    for k in order:
        support = np.count_nonzero(np.abs(residuals[k]) < tol) / len(pts)
        normal = (float(normals[k][0]), float(normals[k][1]), float(normals[k][2]))
        bowl = _fit_bowl(basis, residuals[k], tol) if settings.plane_bowl and not planes else ()
        planes.append(Plane(normal, float(offsets[k]), support, bowl))
    return tuple(planes)
