"""Skills on the Robot interface: scan pose math, pick and place sequences, surface guard."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from covillm.catalog import load_catalog
from covillm.config import CellConfig, ExtrinsicSettings
from covillm.robot import skills
from covillm.robot.base import Robot, RobotError, WorkspaceError


class RecordingRobot(Robot):
    """Test double: records commands; a closing gripper stops at ``part_width`` if set."""

    def __init__(self, part_width: float | None) -> None:
        self.part_width = part_width
        self.moves: list[NDArray[np.float64]] = []
        self.gripper: list[float] = []
        self.width = 0.084
        self.T = skills.top_down(0.3, 0.0, 0.35)

    def connect(self) -> None: ...

    def disconnect(self) -> None: ...

    def flange_pose(self) -> NDArray[np.float64]:
        return self.T

    def move_to(self, T_base_flange: NDArray[np.float64], speed: float | None = None) -> None:
        self.moves.append(np.array(T_base_flange))
        self.T = np.array(T_base_flange)

    def set_gripper(self, width: float) -> None:
        self.gripper.append(width)
        blocked = self.part_width is not None and width < self.part_width
        self.width = self.part_width if blocked else width  # type: ignore[assignment]

    def gripper_width(self) -> float:
        return self.width

    def stop(self) -> None: ...


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), (0.05, -0.08, 0.4), (0.0, 0.0, np.pi / 2)])
def test_scan_pose_puts_the_camera_400_mm_above_looking_down(rpy: tuple[float, ...]) -> None:
    config = CellConfig(extrinsic=ExtrinsicSettings(translation=(0.07, -0.01, 0.03), rpy=rpy))
    T_bc = skills.scan_pose(config) @ config.extrinsic.T_flange_camera
    r = config.robot
    np.testing.assert_allclose(T_bc[:3, 3], [*r.scan_xy, r.surface_z + r.camera_height],
                               atol=1e-12)
    np.testing.assert_allclose(T_bc[:3, 2], [0.0, 0.0, -1.0], atol=1e-12)


def test_default_scan_pose_is_top_down() -> None:
    T = skills.scan_pose(CellConfig())
    np.testing.assert_allclose(T[:3, :3], np.diag([1.0, -1.0, -1.0]), atol=1e-12)


def test_pick_sequence_for_a_pin() -> None:
    config = CellConfig()
    part = load_catalog().get("medium circular pin")
    robot = RecordingRobot(part_width=0.012)
    skills.pick(robot, [0.4, 0.2, 0.05], part, config)
    L = config.robot.gripper_length
    tips = [T[2, 3] - L for T in robot.moves]
    top = config.robot.surface_z + part.standing_height
    assert tips[0] == pytest.approx(top + config.robot.approach_height)
    assert min(tips) == pytest.approx(top - skills.PIN_GRASP_DEPTH)
    assert tips[-1] == pytest.approx(top + config.robot.approach_height)
    for T in robot.moves:
        np.testing.assert_allclose(T[:2, 3], [0.4, 0.2])
        np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)
    assert robot.gripper[-1] == 0.0 and robot.gripper[-2] > part.grasp_width


def test_pick_of_nothing_raises() -> None:
    robot = RecordingRobot(part_width=None)
    part = load_catalog().get("small gear")
    with pytest.raises(RobotError, match="closed on nothing"):
        skills.pick(robot, [0.4, 0.2, 0.0], part, CellConfig())
    assert robot.moves[-1][2, 3] > robot.moves[-2][2, 3]  # backed off upwards


def test_place_presses_the_part_to_the_hole_floor() -> None:
    config = CellConfig()
    catalog = load_catalog()
    part = catalog.get("big rectangular pin")
    robot = RecordingRobot(part_width=0.010)
    T_slot = np.eye(4)
    T_slot[:3, 3] = [0.45, -0.3, 0.025]
    skills.place(robot, T_slot, part, config)
    T_fp = skills.T_flange_part(part, config)
    bottoms = [(T @ T_fp)[2, 3] for T in robot.moves]
    assert bottoms[0] == pytest.approx(0.025 + config.robot.approach_height)
    assert min(bottoms) == pytest.approx(0.025 - catalog.board.hole_depth)
    assert bottoms[-1] == pytest.approx(0.025 + config.robot.approach_height)
    assert robot.gripper[-1] > part.grasp_width  # released


def test_targets_below_the_surface_are_refused_before_moving() -> None:
    config = CellConfig()
    config.robot.surface_z = 0.2  # table top far above where this gear is claimed to be
    robot = RecordingRobot(part_width=0.02)
    part = load_catalog().get("small gear")
    T_slot = np.eye(4)
    T_slot[2, 3] = 0.0
    with pytest.raises(WorkspaceError, match="below the surface"):
        skills.place(robot, T_slot, part, config)
    assert robot.moves == []


@pytest.mark.parametrize("center", [True, False])
def test_centring_turns_the_gripper_at_grasp_depth(center: bool) -> None:
    config = CellConfig()
    part = load_catalog().get("big gear")
    robot = RecordingRobot(part_width=0.06)
    skills.pick(robot, [0.4, 0.2, 0.0], part, config, yaw=0.2, center=center)
    tip = config.robot.surface_z + part.standing_height - skills.grasp_depth(part)
    at_depth = [T for T in robot.moves if abs(T[2, 3] - config.robot.gripper_length - tip) < 1e-9]
    headings = [np.arctan2(T[1, 0], T[0, 0]) for T in at_depth]
    if center:
        assert len(at_depth) == 3
        np.testing.assert_allclose(headings, [0.2, 0.2 + np.pi / 2, 0.2], atol=1e-9)
        assert robot.gripper.count(0.0) == 3
    else:
        assert len(at_depth) == 1 and robot.gripper.count(0.0) == 1
