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
fixed seed, :func:`_draws`); the full-image work is the height, computed in float32 as two small
matrix products and one multiply-add per band of rows that stays in the cache, with NaN marked
in the same band, and the histogram, counted on the raw uint16 image (:func:`histogram_mode_raw`,
bit for bit the float histogram).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Literal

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
_MODE_PROOF_BINS = 8
"""Histogram bins counted exactly, fullest first, before counting every raw value instead."""
_MODE_BINCOUNT_MAX = 65_536
"""Images of at most this many pixels get their histogram mode from one :func:`np.bincount`."""
_HEIGHT_ROWS = 120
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

        and the height is ``F·depth + R``, computed in bands of ``_HEIGHT_ROWS`` rows that stay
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
        rest = np.empty((min(_HEIGHT_ROWS, len(y)), len(x)), dtype=dtype)  # one band's R
        for r in range(0, len(y), _HEIGHT_ROWS):
            band = height[r : r + _HEIGHT_ROWS]
            np.matmul(factor_rows[r : r + _HEIGHT_ROWS], factor_cols, out=band)
            band *= depth[r : r + _HEIGHT_ROWS]
            band += np.matmul(rest_rows[r : r + _HEIGHT_ROWS], rest_cols, out=rest[: len(band)])
            if valid is not None:
                mark_invalid(band, valid[r : r + _HEIGHT_ROWS])
        return height

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        return (*self.normal, self.offset)

    @property
    def tilt_rad(self) -> float:
        """Angle between the plane's normal and the optical axis."""
        return float(np.arccos(min(1.0, abs(self.normal[2]))))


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
    ) -> NDArray[np.floating]:
        """Height of every pixel above the surface (m), ``D = depth·depth_scale`` (metres, or raw
        units with their scale); meaningless where the depth is invalid, and NaN there when
        ``valid`` is given (marked band by band, while the band is in the cache).

        ``mode``: ``d_s − D`` in float64, so that ``height > h_m`` is the paper's
        ``D < d_s − h_m`` exactly. ``plane``: float32 (its rounding, ~10⁻⁷ m, is far below the
        depth noise, and the planes' heights are no quantized levels)."""
        if self.kind == "mode":  # d_s + depth·(−scale), bit for bit d_s − D; in bands (cache)
            out = np.empty(depth.shape, dtype=np.float64)
            for r in range(0, depth.shape[0], _HEIGHT_ROWS):
                band = out[r : r + _HEIGHT_ROWS]
                np.multiply(depth[r : r + _HEIGHT_ROWS], -depth_scale, out=band)
                band += self.depth_m
                if valid is not None:
                    mark_invalid(band, valid[r : r + _HEIGHT_ROWS])
            return out
        if depth.dtype == np.float64:
            depth = depth.astype(np.float32)
        xn, yn = ray_axes(intrinsics)
        if len(self.planes) == 1 and xn.shape[0] == 1 and yn.shape[1] == 1:
            return self.planes[0]._height_separable(depth, xn[0], yn[:, 0], depth_scale, valid)
        height = self.planes[0].height_m(depth, xn, yn, depth_scale)
        for plane in self.planes[1:]:
            np.minimum(height, plane.height_m(depth, xn, yn, depth_scale), out=height)
        if valid is not None:
            mark_invalid(height, valid)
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


def histogram_mode(values: NDArray[np.float64], settings: LocalizationSettings) -> float:
    """Centre of the fullest ``bin_width`` bin of ``values`` on ``[d_min, d_max]``."""
    if values.size == 0:
        raise PerceptionError("no valid depth to take the surface histogram of")
    edges = np.arange(settings.d_min, settings.d_max + settings.bin_width, settings.bin_width)
    counts, edges = np.histogram(values, bins=edges)
    k = int(np.argmax(counts))
    return float(0.5 * (edges[k] + edges[k + 1]))


def _first_raw_at_least(value: float, depth_scale: float) -> int:
    """The smallest raw ``r ≥ 0`` with ``r·depth_scale ≥ value`` (may be 65536: none)."""
    r = max(int(value / depth_scale) - 2, 0)
    while r <= 65535 and r * depth_scale < value:
        r += 1
    return r


@lru_cache(maxsize=8)
def _bin_of_raw(
    depth_scale: float, d_min: float, d_max: float, bin_width: float
) -> tuple[int, NDArray[np.intp]]:
    """``(cap, lut)``: ``lut[r]`` is the :func:`histogram_mode` bin of the depth ``r·scale`` for
    every raw ``r ≤ cap``, or the number of bins ``n`` where it is outside ``(d_min, d_max)``;
    ``cap``, the first raw value at or beyond ``d_max`` (or 65535), stands for all above it
    (cached, read-only)."""
    edges = np.arange(d_min, d_max + bin_width, bin_width)
    n = len(edges) - 1
    cap = min(_first_raw_at_least(d_max, depth_scale), 65535)
    values = np.arange(cap + 1) * depth_scale
    k = np.searchsorted(edges, values, side="right") - 1
    k[values == edges[-1]] = n - 1
    keep = (values > d_min) & (values < d_max) & (k >= 0) & (k < n)
    lut = np.where(keep, k, n).astype(np.intp)
    lut.flags.writeable = False
    return cap, lut


def histogram_mode_raw(
    raw: NDArray[np.uint16],
    depth_scale: float,
    settings: LocalizationSettings,
    total: int | None = None,
) -> float:
    """:func:`histogram_mode` of the depths ``raw·depth_scale`` that lie in ``(d_min, d_max)``
    (pass the ROI of a raw image: the valid depths of it), bit for bit.

    Bin ``k`` of the depths, ``e_k ≤ r·scale < e_k+1`` (the last one closed, as
    :func:`numpy.histogram` counts), is a range of raw values, so its exact count is one
    :func:`cv2.inRange` pass. The bins are counted in the order of a 1-in-16 subsample's
    histogram until the fullest one counted holds more than all pixels not yet counted: then
    no other bin can reach it and it is the (first) fullest bin. Without such a proof after a
    few bins, every raw value is counted (:func:`numpy.bincount`). ``total``, the number of
    pixels of ``raw`` in the range, is counted unless given.
    """
    edges = np.arange(settings.d_min, settings.d_max + settings.bin_width, settings.bin_width)
    n = len(edges) - 1
    lo = _first_raw_at_least(np.nextafter(settings.d_min, np.inf), depth_scale)  # > d_min
    hi = _first_raw_at_least(settings.d_max, depth_scale) - 1  # < d_max
    if lo > hi:
        raise PerceptionError("no valid depth to take the surface histogram of")
    if raw.size <= _MODE_BINCOUNT_MAX:  # small (a subsample): count every raw value at once
        cap, lut = _bin_of_raw(depth_scale, settings.d_min, settings.d_max, settings.bin_width)
        counts = np.bincount(np.take(lut, np.minimum(raw, cap)).ravel(), minlength=n + 1)[:n]
        if not counts.any():
            raise PerceptionError("no valid depth to take the surface histogram of")
        m = int(np.argmax(counts))
        return float(0.5 * (edges[m] + edges[m + 1]))
    if total is None:
        total = int(cv2.countNonZero(cv2.inRange(raw, lo, hi)))
    if total == 0:
        raise PerceptionError("no valid depth to take the surface histogram of")

    def bin_counts(per_raw: NDArray[np.int64]) -> NDArray[np.float64]:
        levels = np.flatnonzero(per_raw)
        values = levels * depth_scale
        in_range = (values > settings.d_min) & (values < settings.d_max)
        levels, values = levels[in_range], values[in_range]
        k = np.searchsorted(edges, values, side="right") - 1
        k[values == edges[-1]] = n - 1
        keep = (k >= 0) & (k < n)
        return np.bincount(k[keep], weights=per_raw[levels][keep], minlength=n).astype(float)

    cap = min(hi + 1, 65535)  # raw values above the range all count as hi + 1 (not binned)

    def per_raw(values: NDArray[np.uint16]) -> NDArray[np.int64]:
        return np.bincount(np.minimum(values.ravel(), np.uint16(cap)))

    guess = bin_counts(per_raw(raw[::4, ::4]))
    best_k, best, counted = -1, -1, 0
    for k in np.argsort(-guess, kind="stable")[:_MODE_PROOF_BINS]:
        a = max(_first_raw_at_least(edges[k], depth_scale), lo)
        if k == n - 1:
            b = min(_first_raw_at_least(np.nextafter(edges[k + 1], np.inf), depth_scale), hi + 1)
        else:
            b = min(_first_raw_at_least(edges[k + 1], depth_scale), hi + 1)
        c = cv2.countNonZero(cv2.inRange(raw, a, b - 1)) if a < b else 0
        counted += c
        if c > best or (c == best and k < best_k):
            best_k, best = int(k), c
        if best > total - counted:
            return float(0.5 * (edges[best_k] + edges[best_k + 1]))
    m = int(np.argmax(bin_counts(per_raw(raw))))
    return float(0.5 * (edges[m] + edges[m + 1]))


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
    planes = _fit_planes(depth, valid, intrinsics, d_s, settings, depth_scale, n_valid)
    return Surface("plane", d_s, planes)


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


def _fit_planes(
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
