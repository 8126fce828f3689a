"""The MuJoCo xArm 6 against its modified-DH table."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from covillm.geometry.transforms import rpy_from_rotation
from covillm.twin import xarm6


@pytest.fixture(scope="module")
def arm() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = xarm6.build_arm_spec().compile()
    return model, mujoco.MjData(model)


def _flange(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray) -> np.ndarray:
    data.qpos[:6] = q
    mujoco.mj_kinematics(model, data)
    b = model.body("flange").id
    T = np.eye(4)
    T[:3, :3] = data.xmat[b].reshape(3, 3)
    T[:3, 3] = data.xpos[b]
    return T


def test_zero_pose_matches_the_sdk() -> None:
    T = xarm6.dh_forward_kinematics(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0.207, 0.0, 0.112], atol=1e-5)
    roll, pitch, yaw = rpy_from_rotation(T[:3, :3])
    assert abs(abs(roll) - np.pi) < 1e-6
    assert abs(pitch) < 1e-6 and abs(yaw) < 1e-6


def test_mujoco_zero_pose(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = arm
    T = _flange(model, data, np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0.207, 0.0, 0.112], atol=1e-5)
    np.testing.assert_allclose(T[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-9)


def test_mujoco_fk_matches_dh_over_random_configurations(
    arm: tuple[mujoco.MjModel, mujoco.MjData],
) -> None:
    model, data = arm
    rng = np.random.default_rng(7)
    lo = np.array([lo for lo, _ in xarm6.JOINT_LIMITS])
    hi = np.array([hi for _, hi in xarm6.JOINT_LIMITS])
    pos_err = rot_err = 0.0
    for _ in range(250):
        q = rng.uniform(lo, hi)
        T_mj = _flange(model, data, q)
        T_dh = xarm6.dh_forward_kinematics(q)
        pos_err = max(pos_err, float(np.linalg.norm(T_mj[:3, 3] - T_dh[:3, 3])))
        rot_err = max(rot_err, float(np.abs(T_mj[:3, :3] - T_dh[:3, :3]).max()))
    assert pos_err < 1e-4
    assert rot_err < 1e-6


def test_single_joint_moves_the_flange_as_dh(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = arm
    q = np.zeros(6)
    q[0] = np.pi / 2  # base yaw swings the zero-pose flange onto +y
    np.testing.assert_allclose(_flange(model, data, q)[:3, 3], [0.0, 0.207, 0.112], atol=1e-5)


def test_joint_limits_are_radians(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, _ = arm
    for name, (lo, hi) in zip(xarm6.JOINT_NAMES, xarm6.JOINT_LIMITS, strict=True):
        np.testing.assert_allclose(model.joint(name).range, [lo, hi])
    np.testing.assert_allclose(model.joint("joint3").range, [-3.927, 0.19199])
    for side in ("left", "right"):
        np.testing.assert_allclose(model.joint(f"{side}_finger_joint").range, [0.0, 0.042])


def test_gripper_tip_and_stroke(arm: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    model, data = arm
    data.qpos[:] = 0.0
    data.qpos[6:8] = 0.042
    mujoco.mj_kinematics(model, data)
    tcp = data.site("tcp").xpos
    np.testing.assert_allclose(tcp, [0.207, 0.0, 0.112 - xarm6.GRIPPER_LENGTH], atol=1e-5)
    gap = data.geom("left_pad").xpos[1] - data.geom("right_pad").xpos[1]
    # pad centres sit half a pad thickness outside the inner faces, which open to the stroke
    assert abs(abs(gap) - (xarm6.GRIPPER_STROKE + xarm6.PAD_THICKNESS)) < 1e-9
