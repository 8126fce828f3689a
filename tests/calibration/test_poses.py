"""The pose plan: enough poses, inside the box, looking at the board, rotating a lot."""

from __future__ import annotations

import itertools

import numpy as np

from covillm.calibration.handeye import check_poses, pose_error
from covillm.calibration.poses import in_box, plan_poses
from covillm.config import CellConfig
from covillm.geometry.transforms import make_T


def test_plan_is_reachable_in_the_box_and_aims_at_the_board() -> None:
    cfg = CellConfig()
    center = make_T(None, [0.38, 0.20, 0.001])
    poses = plan_poses(center, cfg, n=15, seed=2)
    assert len(poses) == 15
    X = cfg.extrinsic.T_flange_camera
    for T in poses:
        assert in_box(T, cfg)
        T_bc = T @ X
        # The optical axis passes through the board's centre.
        d = center[:3, 3] - T_bc[:3, 3]
        off = d - T_bc[:3, 2] * (d @ T_bc[:3, 2])
        assert np.linalg.norm(off) < 1e-6
        assert 0.30 <= np.linalg.norm(d) <= 0.41
    largest = max(pose_error(a, b)[1] for a, b in itertools.combinations(poses, 2))
    assert largest > 40.0
    check_poses(poses)  # no refusal


def test_unreachable_poses_are_dropped() -> None:
    cfg = CellConfig()
    center = make_T(None, [0.38, 0.20, 0.001])
    poses = plan_poses(center, cfg, n=12, reachable=lambda T: T[0, 3] > 0.33)
    assert poses and all(T[0, 3] > 0.33 for T in poses)
