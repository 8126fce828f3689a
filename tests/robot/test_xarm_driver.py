"""The xArm driver without an arm: refusals before any SDK call, and a clear connect failure."""

from __future__ import annotations

import time

import numpy as np
import pytest

from covillm.config import RobotSettings
from covillm.geometry.transforms import make_T
from covillm.robot.base import RobotError, WorkspaceError
from covillm.robot.xarm import XArmConfig, XArmConnectionError, XArmRobot

DOWN = np.diag([1.0, -1.0, -1.0])


def _pose(x: float, y: float, z: float) -> np.ndarray:
    return make_T(DOWN, [x, y, z])


def test_config_from_the_cell_settings() -> None:
    settings = RobotSettings(ip="10.0.0.7", speed_max=0.2, surface_z=0.01)
    cfg = XArmConfig.from_settings(settings)
    assert (cfg.ip, cfg.speed_max, cfg.surface_z) == ("10.0.0.7", 0.2, 0.01)
    assert cfg.workspace_min == settings.workspace_min


def test_bad_config_is_a_robot_error() -> None:
    with pytest.raises(RobotError, match="gripper_force"):
        XArmConfig(gripper_force=0)
    with pytest.raises(RobotError, match="workspace_min"):
        XArmConfig(workspace_min=(1.0, 0.0, 0.0), workspace_max=(0.5, 1.0, 1.0))


@pytest.mark.parametrize(
    ("xyz", "words"),
    [
        ((0.05, 0.0, 0.3), r"flange x = 0\.050 m is outside"),
        ((0.4, 0.6, 0.3), "flange y"),
        ((0.4, 0.0, 0.9), "flange z"),
    ],
)
def test_pose_outside_the_box_is_refused(xyz: tuple[float, float, float], words: str) -> None:
    robot = XArmRobot()
    with pytest.raises(WorkspaceError, match=words):
        robot.move_to(_pose(*xyz))


def test_pose_below_the_surface_is_refused() -> None:
    robot = XArmRobot(XArmConfig(surface_z=0.02, min_surface_clearance=0.05))
    with pytest.raises(WorkspaceError, match=r"below the surface limit 0\.070"):
        robot.move_to(_pose(0.4, 0.0, 0.06))


def test_valid_pose_without_enabled_motion_is_refused() -> None:
    robot = XArmRobot()
    with pytest.raises(RobotError, match="motion is not enabled") as info:
        robot.move_to(_pose(0.4, 0.0, 0.3))
    assert not isinstance(info.value, WorkspaceError)
    with pytest.raises(RobotError, match="motion is not enabled"):
        robot.set_gripper(0.02)
    with pytest.raises(RobotError, match="not connected"):
        robot.flange_pose()
    with pytest.raises(RobotError, match="not connected"):
        robot.gripper_width()


def test_bad_arguments_are_refused() -> None:
    robot = XArmRobot()
    with pytest.raises(RobotError, match="gripper width"):
        robot.set_gripper(0.1)
    with pytest.raises(RobotError, match="speed must be positive"):
        robot.move_to(_pose(0.4, 0.0, 0.3), speed=-0.1)
    with pytest.raises(RobotError, match="4x4"):
        robot.move_to(np.eye(3))


def test_stop_and_disconnect_are_safe_unconnected() -> None:
    robot = XArmRobot()
    robot.stop()
    robot.disconnect()
    robot.disconnect()
    assert not robot.connected and not robot.motion_enabled


def test_connect_to_nothing_fails_fast_and_clearly() -> None:
    robot = XArmRobot(XArmConfig(ip="127.0.0.1"))
    t0 = time.monotonic()
    with pytest.raises(XArmConnectionError, match=r"no xArm controller answers at 127\.0\.0\.1"):
        robot.connect()
    assert time.monotonic() - t0 < 5.0
    assert not robot.connected
    with pytest.raises(RobotError, match="motion is not enabled"):
        robot.move_to(_pose(0.4, 0.0, 0.3))
