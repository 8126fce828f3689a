"""Arms behind one interface: the real xArm 6 (xarm-python-sdk) and the twin's arm."""

from covillm.robot.base import Robot, RobotError, WorkspaceError

__all__ = ["Robot", "RobotError", "WorkspaceError"]
