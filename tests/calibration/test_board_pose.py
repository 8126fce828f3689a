"""The task board's pose from three taught points or marker views; the slots follow it."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.board import slot_pose_base
from covillm.calibration.board_pose import (
    T_plate_marker,
    plate_from_marker,
    plate_from_points,
    slot_pose,
)
from covillm.calibration.errors import CalibrationError
from covillm.calibration.handeye import pose_error
from covillm.config import CellConfig
from covillm.geometry.transforms import T_from_xyz_rpy, invert, make_T, rotation_from_rpy
from tests.calibration.synth_views import view_from


def test_three_points_give_the_plate_frame() -> None:
    T = T_from_xyz_rpy([0.2, -0.45, 0.025], [0.0, 0.0, 0.1])
    pts = [(T @ np.array([*p, 1.0]))[:3] for p in ([0, 0, 0], [0.3, 0, 0], [0.1, 0.25, 0])]
    mm, deg = pose_error(plate_from_points(*pts), T)
    assert mm < 1e-6 and deg < 1e-6
    with pytest.raises(CalibrationError, match="off the x edge"):
        plate_from_points(pts[0], pts[1], (pts[0] + pts[1]) / 2)


def test_marker_views_give_the_plate_and_their_spread() -> None:
    cfg = CellConfig()
    T_true = T_from_xyz_rpy([0.19, -0.46, 0.025], [0.0, 0.0, 0.02])
    X = make_T(rotation_from_rpy(0, 0, 0), [0.075, 0.0, 0.03])
    rng = np.random.default_rng(0)
    views = []
    for k in range(4):
        T_base_camera = make_T(rotation_from_rpy(np.pi + 0.1 * (k - 1.5), 0.05 * k, 0.2 * k),
                               [0.34, -0.16, 0.33])
        T_cm = invert(T_base_camera) @ T_true @ T_plate_marker(cfg)
        views.append((T_base_camera @ invert(X), view_from(T_cm, rng, 0.05)))
    T, spread = plate_from_marker(views, X, cfg)
    mm, deg = pose_error(T, T_true)
    assert mm < 1.0 and deg < 0.1
    assert spread < 1e-3


def test_slots_follow_the_measured_plate() -> None:
    cfg = CellConfig()
    name = "round_16"
    assert np.allclose(slot_pose(name, cfg), slot_pose_base(name, cfg))
    T_default = slot_pose_base(name, cfg)
    cfg.board.xyz = (0.20, -0.45, 0.025)
    T = slot_pose(name, cfg)
    assert not np.allclose(T, T_default)
    assert T[2, 3] == pytest.approx(0.025)
