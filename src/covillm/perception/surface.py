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
points; the full-image work is the height, computed in float32 from a row ``x_n`` and a column
``y_n`` by broadcasting (two temporaries), and the histogram, counted on the raw uint16 image
(:func:`histogram_mode_raw`, bit for bit the float histogram).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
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
        self, depth: NDArray[Any], intrinsics: Intrinsics, depth_scale: float = 1.0
    ) -> NDArray[np.floating]:
        """Height of every pixel above the surface (m), ``D = depth·depth_scale`` (metres, or raw
        units with their scale); meaningless where the depth is invalid.

        ``mode``: ``d_s − D`` in float64, so that ``height > h_m`` is the paper's
        ``D < d_s − h_m`` exactly. ``plane``: float32 (its rounding, ~10⁻⁷ m, is far below the
        depth noise, and the planes' heights are no quantized levels)."""
        if self.kind == "mode":
            if depth_scale != 1.0 or depth.dtype != np.float64:
                depth = np.multiply(depth, depth_scale, dtype=np.float64)
            return self.depth_m - depth
        if depth.dtype == np.float64:
            depth = depth.astype(np.float32)
        xn, yn = ray_axes(intrinsics)
        height = self.planes[0].height_m(depth, xn, yn, depth_scale)
        for plane in self.planes[1:]:
            np.minimum(height, plane.height_m(depth, xn, yn, depth_scale), out=height)
        return height


def _fit_bowl(
    xy: NDArray[np.float64], h: NDArray[np.float64], tol: float
) -> tuple[float, ...]:
    """Least-squares quadratic through the table's residual heights, inliers re-selected twice."""
    A = np.column_stack(
        (np.ones(len(xy)), xy[:, 0], xy[:, 1], xy[:, 0] ** 2, xy[:, 0] * xy[:, 1], xy[:, 1] ** 2)
    )
    keep = np.abs(h) < tol
    coef: NDArray[np.float64] = np.zeros(6)
    last: NDArray[np.bool_] | None = None
    for _ in range(3):
        if np.count_nonzero(keep) < 6 or (last is not None and np.array_equal(keep, last)):
            break  # (the same inliers would give the same fit)
        last = keep
        Ak, hk = A.compress(keep, axis=0), h.compress(keep)
        try:  # the normal equations (Aᵀ A) b = Aᵀ h: a 6x6 solve instead of an N x 6 SVD
            coef = np.linalg.solve(Ak.T @ Ak, Ak.T @ hk)
        except np.linalg.LinAlgError:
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


def histogram_mode_raw(
    raw: NDArray[np.uint16], depth_scale: float, settings: LocalizationSettings
) -> float:
    """:func:`histogram_mode` of the depths ``raw·depth_scale`` that lie in ``(d_min, d_max)``
    (pass the ROI of a raw image: the valid depths of it), bit for bit.

    Bin ``k`` of the depths, ``e_k ≤ r·scale < e_k+1`` (the last one closed, as
    :func:`numpy.histogram` counts), is a range of raw values, so its exact count is one
    :func:`cv2.inRange` pass. The bins are counted in the order of a 1-in-16 subsample's
    histogram until the fullest one counted holds more than all pixels not yet counted: then
    no other bin can reach it and it is the (first) fullest bin. Without such a proof after a
    few bins, every raw value is counted (:func:`numpy.bincount`).
    """
    edges = np.arange(settings.d_min, settings.d_max + settings.bin_width, settings.bin_width)
    n = len(edges) - 1
    lo = _first_raw_at_least(np.nextafter(settings.d_min, np.inf), depth_scale)  # > d_min
    hi = _first_raw_at_least(settings.d_max, depth_scale) - 1  # < d_max
    if lo > hi:
        raise PerceptionError("no valid depth to take the surface histogram of")
    total = cv2.countNonZero(cv2.inRange(raw, lo, hi))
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

    guess = bin_counts(np.bincount(raw[::4, ::4].ravel()))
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
    m = int(np.argmax(bin_counts(np.bincount(raw.ravel()))))
    return float(0.5 * (edges[m] + edges[m + 1]))


def fit_surface(
    depth_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    intrinsics: Intrinsics,
    settings: LocalizationSettings,
    d_s: float | None = None,
) -> Surface:
    """Fit the model ``settings.surface`` to the valid pixels of a depth image (m); ``d_s``,
    the histogram mode of the valid depths, is computed unless given."""
    if d_s is None:
        d_s = histogram_mode(depth_m[valid], settings)
    if settings.surface == "mode":
        return Surface("mode", d_s)
    return Surface("plane", d_s, _fit_planes(depth_m, valid, intrinsics, d_s, settings))


def _plane_through(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Planes through point triples ``p`` (K, 3, 3): unit normals (K, 3) and offsets (K,)."""
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    norm = np.linalg.norm(n, axis=1)
    n = n / np.maximum(norm, 1e-12)[:, None]
    c = -np.einsum("kj,kj->k", n, p[:, 0])
    flip = c < 0
    n[flip], c[flip] = -n[flip], -c[flip]
    n[norm < 1e-12] = 0.0
    return n, c


def _refine(
    pts: NDArray[np.float64], n: NDArray[np.float64], c: float, tol: float
) -> tuple[NDArray[np.float64], float]:
    """Least-squares plane of the inliers, three rounds of re-selecting them: the normal is the
    eigenvector of the inliers' 3x3 scatter matrix with the smallest eigenvalue (what the SVD of
    the centred inliers gives, without the N x 3 decomposition)."""
    last: NDArray[np.bool_] | None = None
    for _ in range(3):
        sel = np.abs(pts @ n + c) < tol
        if last is not None and np.array_equal(sel, last):
            break  # the same inliers give the same plane: the remaining rounds change nothing
        last = sel
        inl = pts.compress(sel, axis=0)
        if len(inl) < 3:
            break
        centre = np.add.reduce(inl, axis=0) / len(inl)
        d = inl - centre
        n = np.linalg.eigh(d.T @ d)[1][:, 0]
        c = -float(n @ centre)
        if c < 0:
            n, c = -n, -c
    return n, c


def _ransac(
    pts: NDArray[np.float64],
    pool: NDArray[np.float64],
    tol: float,
    iterations: int,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Candidate planes from triples of ``pool``, sorted by inlier count over ``pts`` (every
    hypothesis scored at once on a regular subset of at most ``_SCORE_MAX`` points)."""
    tri = pool[rng.integers(0, len(pool), size=(iterations, 3))]
    n, c = _plane_through(tri)
    keep = np.linalg.norm(n, axis=1) > 0
    n, c = n[keep], c[keep]
    sub = pts[:: max(1, len(pts) // _SCORE_MAX)]
    score = np.zeros(len(n), dtype=np.int64)
    for k in range(0, len(n), 64):  # blocks keep the temporaries small (cache-resident)
        r = sub @ n[k : k + 64].T
        r += c[k : k + 64]
        score[k : k + 64] = np.count_nonzero(np.abs(r, out=r) < tol, axis=0)
    order = np.argsort(-score, kind="stable")
    return n[order], c[order]


def _sample(
    valid: NDArray[np.bool_], intrinsics: Intrinsics
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(x_n, y_n)`` (N, 2) and flat indices (N,) of the valid pixels on a regular grid of
    every ``s``-th row and column, ``s`` chosen for about ``_SAMPLE_MAX`` of them."""
    step = max(1, int(np.sqrt(np.count_nonzero(valid) / _SAMPLE_MAX)))
    o = step // 2
    vs, us = np.nonzero(valid[o::step, o::step])
    v, u = o + step * vs, o + step * us
    if intrinsics.has_distortion:
        xn, yn = pixel_rays(intrinsics)
        xy = np.column_stack((xn[v, u], yn[v, u]))
    else:
        xy = np.column_stack(
            ((u - intrinsics.ppx) / intrinsics.fx, (v - intrinsics.ppy) / intrinsics.fy)
        )
    return xy, v * valid.shape[1] + u


def _fit_planes(
    depth_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    intrinsics: Intrinsics,
    d_s: float,
    settings: LocalizationSettings,
) -> tuple[Plane, ...]:
    xy, idx = _sample(valid, intrinsics)
    z = depth_m.ravel()[idx]
    pts = np.column_stack((xy[:, 0] * z, xy[:, 1] * z, z))
    tol = settings.plane_inlier_m
    seeds = pts.compress(np.abs(z - d_s) < settings.plane_seed_band_m, axis=0)
    if len(seeds) < 3 or len(pts) < 3:
        raise PerceptionError("too few valid depth pixels near the surface to fit a plane")
    rng = np.random.default_rng(_RANSAC_SEED)

    n_cand, c_cand = _ransac(pts, seeds, tol, settings.plane_iterations, rng)
    if len(n_cand) == 0:
        raise PerceptionError("the valid depth pixels are collinear; no plane can be fitted")
    n0, c0 = _refine(pts, n_cand[0], float(c_cand[0]), tol)
    normals, offsets = [n0], [c0]
    table = pts.compress(np.abs(pts @ n0 + c0) < tol, axis=0)

    while len(normals) < settings.plane_max_count:
        heights = np.min(pts @ np.array(normals).T + np.array(offsets), axis=1)
        rest = pts.compress(heights > tol, axis=0)
        if len(rest) < settings.plane_min_support * len(pts):
            break
        n_cand, c_cand = _ransac(rest, rest, tol, settings.plane_iterations, rng)
        found = False
        for n, c in zip(n_cand[:_WALL_CANDIDATES], c_cand[:_WALL_CANDIDATES], strict=True):
            share = np.count_nonzero(np.abs(rest @ n + c) < tol) / len(pts)
            if share < settings.plane_min_support:
                break
            n, c = _refine(rest, n, float(c), tol)
            cos = np.abs(np.array(normals) @ n)
            if np.any(cos > np.cos(settings.plane_min_angle)):
                continue
            if np.mean(table @ n + c < -tol) > 0.01:
                continue
            normals.append(n)
            offsets.append(c)
            found = True
            break
        if not found:
            break

    order = np.argsort([-abs(n[2]) for n in normals], kind="stable")  # the floor first
    normals, offsets = [normals[k] for k in order], [offsets[k] for k in order]
    planes = []
    for normal_k, offset_k in zip(normals, offsets, strict=True):
        support = float(np.mean(np.abs(pts @ normal_k + offset_k) < tol))
        normal = (float(normal_k[0]), float(normal_k[1]), float(normal_k[2]))
        planes.append(Plane(normal, float(offset_k), support))
    if settings.plane_bowl:
        planes[0] = replace(planes[0], bowl=_fit_bowl(xy, pts @ normals[0] + offsets[0], tol))
    return tuple(planes)
