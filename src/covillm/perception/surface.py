"""The background surface the parts lie on, and each pixel's height above it.

Two models behind one interface, :func:`fit_surface` → :class:`Surface` with ``height_m``:

``mode`` — the paper's constant surface. ``d_s`` is the histogram mode of the valid depths
(bins of ``bin_width`` on ``(d_min, d_max)``) and the height of a pixel is ``d_s − D``, so that
``height > h_m`` is exactly the paper's ``D < t_obj = d_s − h_m``.

``plane`` — a table plane fitted in camera coordinates. Each valid pixel is deprojected,
``P = (x_n·D, y_n·D, D)``. A plane is ``n·P + c = 0`` with unit ``n`` oriented toward the camera
(``c > 0``), so ``n·P + c`` is the signed height of ``P`` above it. The first plane is found by
RANSAC on triples drawn from pixels within ``plane_seed_band_m`` of ``d_s`` and scored by inliers
(``|n·P + c| < plane_inlier_m``) over all valid pixels, then refined by least squares (SVD of the
centred inliers, three rounds). Beyond a table, the walls of a bin are planes too: up to
``plane_max_count − 1`` further planes are taken from the pixels no accepted plane explains, each
kept only if it holds at least ``plane_min_support`` of the valid pixels, is tilted at least
``plane_min_angle`` from every accepted plane (a box lying flat is never background) and leaves
the first plane's inliers in front of it. The planes are then listed floor first: the one
facing the camera most squarely. A pixel's height is the minimum over the planes: inside
a bin (a convex hollow) that is the height above the nearest wall or floor. With ``plane_bowl``
the table's residual heights (inliers only) get a least-squares quadratic in ``(x_n, y_n)``,
subtracted from its height: real tables sag and the D435's depth bends by a few millimetres toward
the image edges, which a plane alone leaves as ±5 mm of false height.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.errors import PerceptionError

_SAMPLE_MAX = 20_000
"""Valid pixels used to fit planes (a regular subsample of the ROI)."""
_RANSAC_SEED = 0
"""Fixed RNG seed: the same frame always gives the same planes."""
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
        self, depth_m: NDArray[np.float64], xn: NDArray[np.float64], yn: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Signed height above the plane of pixels at normalized coordinates ``(x_n, y_n)``."""
        a, b, c = self.normal
        h = depth_m * (a * xn + b * yn + c) + self.offset
        if self.bowl:
            h = h - _quadratic(self.bowl, xn, yn)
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

    def height_m(self, depth_m: NDArray[np.float64], intrinsics: Intrinsics) -> NDArray[np.float64]:
        """Height of every pixel above the surface (m); meaningless where the depth is invalid."""
        if self.kind == "mode":
            return self.depth_m - depth_m
        xn, yn = pixel_rays(intrinsics)
        height = np.full(depth_m.shape, np.inf)
        for plane in self.planes:
            np.minimum(height, plane.height_m(depth_m, xn, yn), out=height)
        return height


def _quadratic(b: tuple[float, ...] | NDArray[np.float64], x: NDArray, y: NDArray) -> NDArray:
    return b[0] + b[1] * x + b[2] * y + b[3] * x * x + b[4] * x * y + b[5] * y * y


def _fit_bowl(
    xy: NDArray[np.float64], h: NDArray[np.float64], tol: float
) -> tuple[float, ...]:
    """Least-squares quadratic through the table's residual heights, inliers re-selected twice."""
    A = np.column_stack(
        (np.ones(len(xy)), xy[:, 0], xy[:, 1], xy[:, 0] ** 2, xy[:, 0] * xy[:, 1], xy[:, 1] ** 2)
    )
    keep = np.abs(h) < tol
    coef: NDArray[np.float64] = np.zeros(6)
    for _ in range(3):
        if np.count_nonzero(keep) < 6:
            break
        coef = np.asarray(np.linalg.lstsq(A[keep], h[keep], rcond=None)[0], dtype=np.float64)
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


def histogram_mode(values: NDArray[np.float64], settings: LocalizationSettings) -> float:
    """Centre of the fullest ``bin_width`` bin of ``values`` on ``[d_min, d_max]``."""
    if values.size == 0:
        raise PerceptionError("no valid depth to take the surface histogram of")
    edges = np.arange(settings.d_min, settings.d_max + settings.bin_width, settings.bin_width)
    counts, edges = np.histogram(values, bins=edges)
    k = int(np.argmax(counts))
    return float(0.5 * (edges[k] + edges[k + 1]))


def fit_surface(
    depth_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    intrinsics: Intrinsics,
    settings: LocalizationSettings,
) -> Surface:
    """Fit the model ``settings.surface`` to the valid pixels of a depth image (m)."""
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
    """Least-squares plane (SVD of the centred inliers), three rounds of re-selecting inliers."""
    for _ in range(3):
        inl = pts[np.abs(pts @ n + c) < tol]
        if len(inl) < 3:
            break
        centre = inl.mean(axis=0)
        n = np.linalg.svd(inl - centre, full_matrices=False)[2][2]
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
    """Candidate planes from triples of ``pool``, sorted by inlier count over ``pts``."""
    tri = pool[rng.integers(0, len(pool), size=(iterations, 3))]
    n, c = _plane_through(tri)
    keep = np.linalg.norm(n, axis=1) > 0
    n, c = n[keep], c[keep]
    score = np.zeros(len(n), dtype=np.int64)
    for k in range(0, len(n), 64):
        score[k : k + 64] = (np.abs(pts @ n[k : k + 64].T + c[k : k + 64]) < tol).sum(axis=0)
    order = np.argsort(-score, kind="stable")
    return n[order], c[order]


def _fit_planes(
    depth_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    intrinsics: Intrinsics,
    d_s: float,
    settings: LocalizationSettings,
) -> tuple[Plane, ...]:
    xn, yn = pixel_rays(intrinsics)
    idx = np.flatnonzero(valid)
    idx = idx[:: max(1, len(idx) // _SAMPLE_MAX)]
    z = depth_m.ravel()[idx]
    xy = np.column_stack((xn.ravel()[idx], yn.ravel()[idx]))
    pts = np.column_stack((xy[:, 0] * z, xy[:, 1] * z, z))
    tol = settings.plane_inlier_m
    seeds = pts[np.abs(z - d_s) < settings.plane_seed_band_m]
    if len(seeds) < 3 or len(pts) < 3:
        raise PerceptionError("too few valid depth pixels near the surface to fit a plane")
    rng = np.random.default_rng(_RANSAC_SEED)

    n_cand, c_cand = _ransac(pts, seeds, tol, settings.plane_iterations, rng)
    if len(n_cand) == 0:
        raise PerceptionError("the valid depth pixels are collinear; no plane can be fitted")
    n0, c0 = _refine(pts, n_cand[0], float(c_cand[0]), tol)
    normals, offsets = [n0], [c0]
    table = pts[np.abs(pts @ n0 + c0) < tol]

    while len(normals) < settings.plane_max_count:
        heights = np.min(pts @ np.array(normals).T + np.array(offsets), axis=1)
        rest = pts[heights > tol]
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
