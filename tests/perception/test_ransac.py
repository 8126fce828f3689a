"""RANSAC primitives shared by the table fit and the supports (perception/ransac.py)."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.config import LocalizationSettings
from covillm.perception import planes, ransac
from covillm.perception.ransac import candidates, draws, fit_plane, planes_through, refine


def _plane_points(n: np.ndarray, c: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """(3, count) points on ``n·P + c = 0`` around the optical axis, ~0.4 m away."""
    xy = rng.uniform(-0.1, 0.1, (2, count))
    z = -(n[0] * xy[0] + n[1] * xy[1] + c) / n[2]
    return np.vstack((xy, z))


def test_fit_plane_finds_a_plane_among_outliers() -> None:
    rng = np.random.default_rng(0)
    n = np.array([0.05, -0.03, -1.0])
    n /= np.linalg.norm(n)
    pts = _plane_points(n, 0.4, 600, rng)
    pts[2] += rng.normal(0, 0.0005, 600)
    pts[2, :150] -= rng.uniform(0.01, 0.05, 150)  # parts standing on it
    fit = fit_plane(pts, 0.004, 120)
    assert fit is not None
    normal, offset = fit
    assert abs(float(normal @ n)) == pytest.approx(1.0, abs=1e-4)
    assert offset == pytest.approx(0.4, abs=0.001)


def test_planes_through_triples_face_the_camera_and_skip_degenerate_ones() -> None:
    pool = np.array([[0.0, 0.1, 0.0, 0.2], [0.0, 0.0, 0.1, 0.0], [0.5, 0.5, 0.5, 0.5]])
    pick = np.array([[0, 1, 2], [0, 1, 3]])  # the second triple is collinear
    n, c = planes_through(pool, pick)
    assert n.shape == (1, 3)
    np.testing.assert_allclose(n[0], [0.0, 0.0, -1.0], atol=1e-12)  # toward the camera
    assert c[0] == pytest.approx(0.5)


def test_refine_is_the_least_squares_plane_of_the_inliers() -> None:
    rng = np.random.default_rng(1)
    n = np.array([0.1, 0.0, -1.0])
    n /= np.linalg.norm(n)
    pts = _plane_points(n, 0.45, 800, rng)
    pts[2] += rng.normal(0, 0.0008, 800)
    tilted = n + np.array([0.01, -0.01, 0.0])
    n_fit, c_fit = refine(pts, tilted / np.linalg.norm(tilted), 0.45, 0.004)
    centred = pts - pts.mean(axis=1, keepdims=True)
    expected = np.linalg.svd(centred.T, full_matrices=False)[2][-1]
    assert abs(float(n_fit @ expected)) == pytest.approx(1.0, abs=1e-9)
    assert c_fit > 0


def test_the_wall_search_scores_only_tilted_candidates(monkeypatch: pytest.MonkeyPatch) -> None:
    """A platform's top is no wall: its flat candidates are dropped before any is scored."""
    rng = np.random.default_rng(2)
    table_n = np.array([0.0, 0.0, -1.0])
    top = _plane_points(table_n, 0.36, 400, rng)  # 40 mm above a table at 0.40 m
    settings = LocalizationSettings()
    u = draws(settings.plane_max_count, settings.plane_iterations)[1]
    scored: list[int] = []
    real_score = ransac.score

    def counting(pts: np.ndarray, n: np.ndarray, c: np.ndarray, tol: float) -> np.ndarray:
        scored.append(len(n))
        return real_score(pts, n, c, tol)

    monkeypatch.setattr(planes, "score", counting)
    table = _plane_points(table_n, 0.40, 400, rng)
    assert planes._wall(top, 3000, table, [table_n], settings, u) is None
    assert sum(scored) < len(candidates(top, u)[0]) // 10


def test_draws_needed_is_the_stopping_rule() -> None:
    """(1 − w³)^k ≤ 1 − p at k = draws_needed(w, p), and not one draw earlier."""
    for w in (0.2, 0.46, 0.63, 0.84):
        k = ransac.draws_needed(w, 0.9999)
        assert (1 - w**3) ** k == pytest.approx(1e-4, rel=1e-9)
        assert (1 - w**3) ** np.floor(k) > 1e-4 or k == np.floor(k)
    assert ransac.draws_needed(0.0) == float("inf")
    assert ransac.draws_needed(1.0) == 0.0
    assert ransac.draws_needed(0.84) < ransac.FIRST_BATCH


def test_best_hypothesis_stops_early_only_when_the_rule_allows(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    rng = np.random.default_rng(3)
    n = np.array([0.02, 0.01, -1.0])
    n /= np.linalg.norm(n)
    u = draws(1, 200)[0]
    scored: list[int] = []
    real_score = ransac.score

    def counting(pts: np.ndarray, nn: np.ndarray, c: np.ndarray, tol: float) -> np.ndarray:
        scored.append(len(nn))
        return real_score(pts, nn, c, tol)

    monkeypatch.setattr(ransac, "score", counting)
    flat = _plane_points(n, 0.4, 3000, rng)
    flat[2, :300] -= rng.uniform(0.01, 0.05, 300)  # 90 % on the plane: the first batch suffices
    best = ransac.best_hypothesis(flat, flat, u, 0.004)
    assert best is not None and abs(float(best[0] @ n)) > 1 - 1e-4
    assert sum(scored) <= ransac.FIRST_BATCH
    scored.clear()
    mixed = _plane_points(n, 0.4, 3000, rng)
    mixed[2, :2400] -= rng.uniform(0.01, 0.2, 2400)  # 20 % on it: every draw is scored
    ransac.best_hypothesis(mixed, mixed, u, 0.004)
    assert sum(scored) > ransac.FIRST_BATCH
    # scoring every draw of the first batch agrees with the batch-wise search
    n_all, c_all = candidates(flat, u[: ransac.FIRST_BATCH])
    k = int(np.argmax(real_score(flat, n_all, c_all, 0.004)))
    assert best is not None and np.array_equal(best[0], n_all[k])


def test_refine_residual_is_the_refined_planes_heights() -> None:
    rng = np.random.default_rng(4)
    n = np.array([0.0, 0.05, -1.0])
    n /= np.linalg.norm(n)
    pts = _plane_points(n, 0.42, 900, rng)
    pts[2] += rng.normal(0, 0.0007, 900)
    n_fit, c_fit, r = ransac.refine_residual(pts, n, 0.42, 0.004)
    assert np.array_equal(r, n_fit @ pts + c_fit)
    n2, c2 = refine(pts, n, 0.42, 0.004)
    assert np.array_equal(n2, n_fit) and c2 == c_fit


def test_the_wall_search_draws_no_more_than_a_wall_of_the_least_share_needs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A wall holds ≥ plane_min_support · n of the rest: a small rest needs fewer draws."""
    rng = np.random.default_rng(5)
    table_n = np.array([0.0, 0.0, -1.0])
    settings = LocalizationSettings()
    u = draws(settings.plane_max_count, settings.plane_iterations)[1]
    drawn: list[int] = []
    real = ransac.candidates

    def recording(pool: np.ndarray, uu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        drawn.append(len(uu))
        return real(pool, uu)

    monkeypatch.setattr(planes, "candidates", recording)
    table = _plane_points(table_n, 0.40, 400, rng)
    small = _plane_points(table_n, 0.36, 375, rng)  # a platform's top: 12.5 % of n = 3000
    planes._wall(small, 3000, lambda: table, [table_n], settings, u)
    s = settings.plane_min_support * 3000 / 375
    assert drawn[-1] == int(np.ceil(ransac.draws_needed(s))) < len(u)
    large = _plane_points(table_n, 0.36, 1500, rng)  # half the sample: every draw
    planes._wall(large, 3000, lambda: table, [table_n], settings, u)
    assert drawn[-1] == len(u)
