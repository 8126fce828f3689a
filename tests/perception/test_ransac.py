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
