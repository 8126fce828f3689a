"""Settings of the real xArm 6 + Gripper G2 driver, in SI units.

:meth:`XArmConfig.from_settings` takes them from the cell's ``[robot]`` section; the driver
converts to the SDK's millimetres and degrees at its boundary only.
"""

from __future__ import annotations

from dataclasses import dataclass

from covillm.config import RobotSettings
from covillm.robot.base import RobotError

GRIPPER_STROKE_M = 0.084
"""Full opening of the Gripper G2 (m)."""


@dataclass(frozen=True)
class XArmConfig:
    """Connection, safety box and motion caps of one arm.

    ``workspace_min``/``workspace_max`` bound the flange position in the base frame (m);
    ``min_surface_clearance`` is how far above ``surface_z`` the flange must stay.
    ``joint_ranges`` (rad, one ``(min, max)`` per joint J1…J6) are set as the controller's
    reduced joint ranges; ``None`` leaves the arm's own.
    Gripper speed is m/s (the G2 takes 15–225 mm/s), force 1–100 (the G2's own scale).
    """

    ip: str = "192.168.1.185"
    speed_max: float = 0.10
    accel_max: float = 0.5
    workspace_min: tuple[float, float, float] = (0.10, -0.45, 0.0)
    workspace_max: tuple[float, float, float] = (0.70, 0.45, 0.65)
    surface_z: float = 0.0
    min_surface_clearance: float = 0.0
    gripper: bool = True
    gripper_speed: float = 0.10
    gripper_force: int = 50
    move_timeout_s: float = 60.0
    gripper_timeout_s: float = 10.0
    flange_tcp: bool = True
    controller_limits: bool = True
    collision_sensitivity: int = 3
    joint_ranges: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self) -> None:
        if self.speed_max <= 0 or self.accel_max <= 0:
            raise RobotError("xArm speed_max and accel_max must be positive")
        if any(lo >= hi for lo, hi in zip(self.workspace_min, self.workspace_max, strict=True)):
            raise RobotError("xArm workspace_min must be below workspace_max on every axis")
        if not 0.015 <= self.gripper_speed <= 0.225:
            raise RobotError(f"gripper_speed {self.gripper_speed} m/s outside 0.015–0.225 m/s")
        if not 0 <= self.collision_sensitivity <= 5:
            raise RobotError(f"collision_sensitivity {self.collision_sensitivity} outside 0–5")
        if not 1 <= self.gripper_force <= 100:
            raise RobotError(f"gripper_force {self.gripper_force} outside 1–100")
        if self.joint_ranges is not None:
            if len(self.joint_ranges) != 6:
                raise RobotError(f"joint_ranges needs 6 (min, max) pairs for the xArm 6, got "
                                 f"{len(self.joint_ranges)}")
            if any(not lo < hi for lo, hi in self.joint_ranges):
                raise RobotError("joint_ranges: each joint's min must be below its max")

    @classmethod
    def from_settings(cls, settings: RobotSettings) -> XArmConfig:
        """The driver's settings from the cell configuration's ``[robot]`` section."""
        return cls(
            ip=settings.ip,
            speed_max=settings.speed_max,
            accel_max=settings.accel_max,
            workspace_min=settings.workspace_min,
            workspace_max=settings.workspace_max,
            surface_z=settings.surface_z,
            joint_ranges=settings.joint_ranges,
        )
