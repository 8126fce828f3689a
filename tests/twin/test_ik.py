"""Damped least-squares IK of the twin's arm."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.catalog import load_catalog
from covillm.config import CellConfig
from covillm.geometry.transforms import T_from_xyz_rpy
from covillm.twin import xarm6
from covillm.twin.ik import ArmIK, rotation_error
from covillm.twin.scene import HOME_Q, T_base_plate, slot_pose_base


@pytest.fixture(scope="module")
def ik() -> ArmIK:
    return ArmIK(xarm6.build_arm_spec().compile())


def test_random_poses_above_the_board_are_reached(ik: ArmIK) -> None:
    config = CellConfig()
    slots = np.array([slot_pose_base(s.name, config)[:3, 3] for s in load_catalog().slots])
    lo, hi = slots[:, :2].min(axis=0) - 0.02, slots[:, :2].max(axis=0) + 0.02
    top = T_base_plate(config)[2, 3]
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(60):
        x, y = rng.uniform(lo, hi)
        z = top + config.robot.gripper_length + rng.uniform(0.0, 0.25)
        T = T_from_xyz_rpy([x, y, z], [np.pi, 0.0, rng.uniform(-np.pi / 2, np.pi / 2)])
        res = ik.solve(T, np.array(HOME_Q))
        assert res.success, (x, y, z)
        # independent check through the DH chain, not the solver's own model
        T_dh = xarm6.dh_forward_kinematics(res.q)
        worst = max(worst, float(np.linalg.norm(T_dh[:3, 3] - T[:3, 3])))
        assert np.linalg.norm(rotation_error(T[:3, :3], T_dh[:3, :3])) < 1e-3
    assert worst <= 1e-3


def test_solution_respects_joint_limits(ik: ArmIK) -> None:
    T = T_from_xyz_rpy([0.45, -0.3, 0.25], [np.pi, 0.0, 0.4])
    res = ik.solve(T, np.array(HOME_Q))
    assert res.success
    assert np.all(res.q >= ik.lo) and np.all(res.q <= ik.hi)


def test_unreachable_pose_fails(ik: ArmIK) -> None:
    res = ik.solve(T_from_xyz_rpy([1.2, 0.0, 0.3], [np.pi, 0.0, 0.0]), np.array(HOME_Q))
    assert not res.success
    assert res.pos_err > 0.1


def test_rotation_error_is_the_axis_angle() -> None:
    R0 = np.eye(3)
    R1 = T_from_xyz_rpy([0, 0, 0], [0.0, 0.0, 0.3])[:3, :3]
    np.testing.assert_allclose(rotation_error(R1, R0), [0.0, 0.0, 0.3], atol=1e-12)
