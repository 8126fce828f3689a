"""RANSAC planes through 3-D points, refined by least squares: the primitives the table fit
(:mod:`covillm.perception.planes`) and the supports (:mod:`covillm.perception.supports`) share.

A plane is ``n·P + c = 0`` with unit ``n`` and ``c ≥ 0`` (oriented toward the camera, which sits
at the origin), so ``n·P + c`` is the signed height of ``P`` above it.

* Hypotheses: planes through point triples, ``n = e1 × e2 / |e1 × e2|`` with ``e1 = p1 − p0``,
  ``e2 = p2 − p0``, ``c = −n·p0``; the triples are the fixed draws ``⌊u·N⌋`` of
  :func:`draws` (the same frame always gives the same planes).
* Score: the inliers ``|n·P + c| < tol`` on a regular subset of at most ``SCORE_MAX`` points,
  all hypotheses of a batch at once (one (K, 3) @ (3, M) product).
* Stopping (:func:`best_hypothesis`): the draws are scored in two batches, the first
  ``FIRST_BATCH`` and then the rest. A triple is all inliers with probability ``w³`` when a
  share ``w`` of the pool lies on the plane, so after ``k`` draws none was with probability
  ``(1 − w³)^k``; with ``w`` estimated by the best hypothesis' inlier share ``ŵ`` (a lower bound
  of the plane's true share, up to the subset's sampling), the second batch is skipped when
  ``(1 − ŵ³)^k ≤ 1 − CONFIDENCE``, i.e. ``k ≥ ln(1 − CONFIDENCE) / ln(1 − ŵ³)``
  (:func:`draws_needed`). The table fit uses it (a table holding 84 % of the sample needs 11 draws);
  a support's top (:func:`fit_plane`) scores all its draws. The wall search
  (:mod:`covillm.perception.planes`) bounds its draws by the least share a wall must hold.
* Refinement: the normal is the eigenvector of the inliers' 3x3 scatter matrix with the
  smallest eigenvalue (the SVD of the centred inliers, without the N x 3 decomposition), up to
  three rounds of re-selecting the inliers.

Points are held as (3, N) arrays (``x``, ``y``, ``z`` rows): selecting inliers, their centroid
and their scatter then run over contiguous rows, which on a few thousand points costs a third
of the same work on (N, 3).
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

SCORE_MAX = 300
"""RANSAC hypotheses are ranked on at most this many points (every k-th)."""
FIRST_BATCH = 20
"""Draws scored before the stopping rule is first asked."""
CONFIDENCE = 0.9999
"""Probability that some scored draw was a triple of inliers, when the second batch is skipped."""
_RANSAC_SEED = 0
"""Fixed RNG seed: the same frame always gives the same planes."""

Points = NDArray[np.float64]
"""(3, N): the rows are x, y, z (m)."""


@lru_cache(maxsize=8)
def draws(calls: int, iterations: int) -> NDArray[np.float64]:
    """Uniform numbers in [0, 1), (calls, iterations, 3), drawn once from the fixed seed: the
    ``j``-th RANSAC of a frame takes the point ``⌊u·N⌋`` of its pool of ``N`` for each ``u`` of
    block ``j`` (read-only)."""
    u = np.random.default_rng(_RANSAC_SEED).random((calls, iterations, 3))
    u.flags.writeable = False
    return u


def planes_through(
    pool: Points, pick: NDArray[np.intp]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Planes through the triples ``pool[:, pick[k]]`` (``pick`` (K, 3) column indices): unit
    normals (K', 3) and offsets (K',), oriented so that ``c ≥ 0``; degenerate triples
    (``|e1 × e2| < 10⁻¹²``) are left out."""
    x, y, z = pool.take(pick, axis=1)  # each (K, 3)
    x0, y0, z0 = x[:, 0], y[:, 0], z[:, 0]
    ax, ay, az = x[:, 1] - x0, y[:, 1] - y0, z[:, 1] - z0
    bx, by, bz = x[:, 2] - x0, y[:, 2] - y0, z[:, 2] - z0
    n = np.empty((len(pick), 3))
    n[:, 0] = ay * bz - az * by
    n[:, 1] = az * bx - ax * bz
    n[:, 2] = ax * by - ay * bx
    norm = np.sqrt(np.add.reduce(n * n, axis=1))
    ok = norm >= 1e-12
    if not ok.all():
        n, norm, x0, y0, z0 = n[ok], norm[ok], x0[ok], y0[ok], z0[ok]
    n /= norm[:, None]
    c = -(n[:, 0] * x0 + n[:, 1] * y0 + n[:, 2] * z0)
    flip = c < 0  # negated in place, where they are negative (exact, no gather)
    np.negative(n, out=n, where=flip[:, None])
    np.negative(c, out=c, where=flip)
    return n, c


def candidates(
    pool: Points, u: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The hypotheses through triples of ``pool`` at the draws ``u`` (K, 3)."""
    pick = (u * pool.shape[1]).astype(np.intp)
    np.minimum(pick, pool.shape[1] - 1, out=pick)
    return planes_through(pool, pick)


def score(
    pts: Points, n: NDArray[np.float64], c: NDArray[np.float64], tol: float
) -> NDArray[np.intp]:
    """Inlier counts ``#{|n·P + c| < tol}`` of every hypothesis over a regular subset of at most
    ``SCORE_MAX`` of ``pts`` (every k-th)."""
    sub = pts[:, :: max(1, pts.shape[1] // SCORE_MAX)]
    r = n @ sub  # (K, ≤ 2·SCORE_MAX) residuals, small enough to stay in the cache
    r += c[:, None]
    inliers = np.abs(r, out=r) < tol
    # counted per row by OpenCV's uint8 sum (numpy's bool-to-int reduction casts in chunks)
    counts = cv2.reduce(inliers.view(np.uint8), 1, cv2.REDUCE_SUM, dtype=cv2.CV_32S)
    return np.asarray(counts, dtype=np.intp).ravel()


def draws_needed(share: float, confidence: float = CONFIDENCE) -> float:
    """Draws ``k`` after which no triple of inliers of a plane holding ``share`` of the pool was
    drawn with probability at most ``1 − confidence``: ``ln(1 − confidence) / ln(1 − share³)``
    (infinite for ``share = 0``, 0 for ``share = 1``)."""
    w3 = min(max(share, 0.0), 1.0) ** 3
    if w3 <= 0.0:
        return float("inf")
    if w3 >= 1.0:
        return 0.0
    return float(np.log1p(-confidence) / np.log1p(-w3))


def best_hypothesis(
    pool: Points, pts: Points, u: NDArray[np.float64], tol: float
) -> tuple[NDArray[np.float64], float] | None:
    """The hypothesis through triples of ``pool`` (draws ``u``) with the most inliers among
    ``pts`` (:func:`score`; the first of the best), scoring the first ``FIRST_BATCH`` draws and
    the rest only when the stopping rule (module docs) asks for more; None when every triple
    is degenerate."""
    m = pts[:, :: max(1, pts.shape[1] // SCORE_MAX)].shape[1]  # the scoring subset's size
    best: tuple[NDArray[np.float64], float] | None = None
    best_count = -1
    for lo, hi in ((0, min(FIRST_BATCH, len(u))), (min(FIRST_BATCH, len(u)), len(u))):
        if hi > lo:
            n, c = candidates(pool, u[lo:hi])
            if len(n):
                counts = score(pts, n, c, tol)
                k = int(np.argmax(counts))
                if counts[k] > best_count:  # a later batch wins only when strictly better
                    best, best_count = (n[k], float(c[k])), int(counts[k])
        if best is not None and draws_needed(best_count / m) <= hi:
            break
    return best


def smallest_eigenvector(S: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit eigenvector of the symmetric 3x3 ``S`` with the smallest eigenvalue."""
    ok, _, vectors = cv2.eigen(S)  # eigenvalues descending, eigenvectors as rows
    if ok:
        return np.asarray(vectors[2], dtype=np.float64)
    return np.asarray(np.linalg.eigh(S)[1][:, 0], dtype=np.float64)


def refine(
    pts: Points, n: NDArray[np.float64], c: float, tol: float
) -> tuple[NDArray[np.float64], float]:
    """Least-squares plane of the inliers of ``(n, c)`` among ``pts``, three rounds of
    re-selecting them (a round whose inliers repeat the last ones ends it)."""
    n, c, _ = refine_residual(pts, n, c, tol)
    return n, c


def refine_residual(
    pts: Points, n: NDArray[np.float64], c: float, tol: float
) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]:
    """:func:`refine`, and the signed heights ``n·P + c`` of ``pts`` above the refined plane
    (the last round's, when it ended the refinement; computed once more otherwise)."""
    last: NDArray[np.bool_] | None = None
    r: NDArray[np.float64] | None = None
    for _ in range(3):
        r = n @ pts + c
        sel = np.abs(r) < tol
        if last is not None and np.array_equal(sel, last):
            return n, c, r  # the same inliers give the same plane: the rest changes nothing
        last = sel
        inl = pts.compress(sel, axis=1)
        if inl.shape[1] < 3:
            return n, c, r
        centre = np.add.reduce(inl, axis=1) / inl.shape[1]
        d = inl - centre[:, None]
        n = smallest_eigenvector(d @ d.T)
        c = -float(n @ centre)
        if c < 0:
            n, c = -n, -c
    return n, c, n @ pts + c


def fit_plane(
    pts: Points, tol: float, iterations: int
) -> tuple[NDArray[np.float64], float] | None:
    """One plane ``n·P + c = 0`` (``c ≥ 0``) through ``pts`` (3, N): the best of ``iterations``
    RANSAC triples, refined by least squares on its
    inliers; None when every triple is degenerate. The table's own fit, for any other flat
    region (a support's top)."""
    if pts.shape[1] < 3:
        return None
    # every draw is scored: stopping early (a top holding 63 % of its footprint needs 32 of
    # the 60) moved one part's top-face centre by 0.01 px on one of 801 dev frames, for a
    # gain of 0.01 ms
    n, c = candidates(pts, draws(1, iterations)[0])
    if len(n) == 0:
        return None
    best = int(np.argmax(score(pts, n, c, tol)))
    return refine(pts, n[best], float(c[best]), tol)
