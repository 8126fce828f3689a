"""Hand-eye on synthetic views: the methods and the refinement recover X; bad data is refused."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.calibration.errors import (
    DuplicatePosesError,
    TooFewPosesError,
    TooLittleRotationError,
)
from covillm.calibration.handeye import METHODS, axxb_residual, calibrate, check_poses, pose_error
from covillm.geometry.transforms import make_T, rotation_from_rpy
from tests.calibration.synth_views import T_BASE_BOARD, X_TRUE, K, samples


def test_all_methods_and_the_refinement_recover_x() -> None:
    s = samples(12, seed=3, noise_px=0.2)
    res = calibrate(s, K)
    assert set(METHODS) | {"refined"} == set(res.methods)
    solved = [m for m in res.methods.values() if m.T_flange_camera is not None]
    # OpenCV's Andreff may raise on good data (opencv/opencv#17986); its error is kept.
    assert all(m.error for m in res.methods.values() if m.T_flange_camera is None)
    assert len(solved) >= 5
    for m in solved:
        assert m.T_flange_camera is not None
        mm, deg = pose_error(m.T_flange_camera, X_TRUE)
        assert mm < 3.0 and deg < 0.5, (m.name, mm, deg)
    mm, deg = pose_error(res.T_flange_camera, X_TRUE)
    assert mm < 0.5 and deg < 0.1
    assert res.kept.reprojection_px <= min(m.reprojection_px for m in res.methods.values()) + 1e-9
    bmm, bdeg = pose_error(res.T_base_board, T_BASE_BOARD)
    assert bmm < 0.5 and bdeg < 0.1
    assert len(res.per_view_px) == 12


def test_exact_data_has_zero_residual_and_noise_does_not() -> None:
    exact = samples(8, seed=1, noise_px=0.0)
    mm, deg = axxb_residual(X_TRUE, exact)
    assert mm < 1e-3 and deg < 1e-4
    noisy = samples(8, seed=1, noise_px=1.0)
    assert axxb_residual(X_TRUE, noisy)[0] > 10 * mm


def test_too_few_poses() -> None:
    with pytest.raises(TooFewPosesError, match="at least 5 poses"):
        check_poses([s.T_base_flange for s in samples(3)])


def test_one_rotation_only() -> None:
    R = rotation_from_rpy(np.pi, 0, 0)
    poses = [make_T(R, [0.3 + 0.02 * k, 0.1 * (k % 2), 0.4]) for k in range(8)]
    with pytest.raises(TooLittleRotationError, match=r"rotate at most 0\.0°"):
        check_poses(poses)


def test_rotation_about_a_single_axis() -> None:
    poses = [make_T(rotation_from_rpy(np.pi, 0, np.radians(20 * k)), [0.3, 0.0, 0.4 + 0.01 * k])
             for k in range(8)]
    with pytest.raises(TooLittleRotationError, match="same axis"):
        check_poses(poses)


def test_duplicate_poses() -> None:
    poses = [s.T_base_flange for s in samples(6)]
    poses.append(poses[2].copy())
    with pytest.raises(DuplicatePosesError, match="poses 3 and 7"):
        check_poses(poses)
