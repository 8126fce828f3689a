"""The twin arm behind the Robot interface: motion, speed cap, refusals, gripper."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.robot.base import RobotError, WorkspaceError
from covillm.robot.skills import top_down
from covillm.twin.arm import TwinArm
from covillm.twin.scene import build_scene


@pytest.fixture
def arm() -> TwinArm:
    robot = TwinArm(build_scene(["medium gear"], seed=2))
    robot.connect()
    return robot


def test_move_reaches_the_pose_at_capped_speed(arm: TwinArm) -> None:
    start = arm.flange_pose()
    target = top_down(0.40, -0.10, 0.30, yaw=0.3)
    t0 = arm.sim_time
    arm.move_to(target, speed=5.0)  # asks for more than speed_max
    reached = arm.flange_pose()
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-4
    assert np.abs(reached[:3, :3] - target[:3, :3]).max() < 1e-3
    dist = np.linalg.norm(target[:3, 3] - start[:3, 3])
    assert arm.sim_time - t0 >= dist / arm.config.robot.speed_max
    assert arm.step_count > 0 and arm.wall_time > 0


@pytest.mark.parametrize(
    ("target", "message"),
    [
        (top_down(0.90, 0.0, 0.30), "outside the workspace box"),
        (top_down(0.40, 0.0, 0.10), "below the surface"),
        (top_down(0.69, 0.44, 0.20), "unreachable"),
        (np.diag([1.0, 1.0, 1.0, 2.0]), "last row"),
    ],
)
def test_refused_targets_do_not_move_the_arm(arm: TwinArm, target: np.ndarray,
                                             message: str) -> None:
    q, steps = arm.q, arm.step_count
    with pytest.raises(WorkspaceError, match=message):
        arm.move_to(target)
    np.testing.assert_array_equal(arm.q, q)
    assert arm.step_count == steps


def test_commands_need_a_connection() -> None:
    robot = TwinArm(build_scene([], seed=0))
    with pytest.raises(RobotError, match="not connected"):
        robot.move_to(top_down(0.3, 0.0, 0.35))
    robot.connect()
    robot.stop()
    with pytest.raises(RobotError, match="not connected"):
        robot.set_gripper(0.02)


def test_gripper_range_and_closing_on_nothing(arm: TwinArm) -> None:
    with pytest.raises(RobotError, match="outside"):
        arm.set_gripper(0.1)
    arm.set_gripper(0.03)
    assert abs(arm.gripper_width() - 0.03) < 5e-4
    arm.close_gripper()
    assert arm.gripper_width() < 1e-3
    assert arm.held_part is None
    arm.open_gripper()
    assert arm.gripper_width() > 0.083


def test_stop_from_another_thread_ends_a_motion_at_its_next_tick(arm: TwinArm) -> None:
    import threading

    start = arm.flange_pose()[:3, 3].copy()
    target = top_down(0.40, -0.10, 0.30, yaw=0.3)
    ticks: list[float] = []

    def tick() -> None:
        ticks.append(arm.sim_time)
        if len(ticks) == 20:  # mid-way: stop from another thread, as the console's e-stop does
            t = threading.Thread(target=arm.stop)
            t.start()
            t.join()

    arm.on_tick.append(tick)
    with pytest.raises(RobotError, match="stopped"):
        arm.move_to(target)
    assert len(ticks) == 20  # not one tick more
    held = arm.q.copy()
    arm.wait(0.5)  # the joints hold where the stop found them
    assert np.abs(arm.q - held).max() < 1e-3
    moved = np.linalg.norm(arm.flange_pose()[:3, 3] - start)
    assert 0 < moved < np.linalg.norm(target[:3, 3] - start)
    with pytest.raises(RobotError, match="not connected"):
        arm.move_to(target)


def test_on_tick_hooks_see_every_control_tick(arm: TwinArm) -> None:
    seen: list[float] = []
    arm.on_tick.append(lambda: seen.append(arm.sim_time))
    arm.set_gripper(0.05)
    assert len(seen) > 5 and seen == sorted(seen)
