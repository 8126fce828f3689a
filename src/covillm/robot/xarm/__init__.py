"""The real UFactory xArm 6 + Gripper G2 behind :class:`~covillm.robot.base.Robot`."""

from covillm.robot.xarm.codes import (
    XArmConnectionError,
    XArmControllerError,
    XArmEmergencyStopError,
    XArmError,
    XArmGripperError,
    XArmLimitError,
    XArmNotReadyError,
    XArmParameterError,
    XArmTimeoutError,
)
from covillm.robot.xarm.config import XArmConfig
from covillm.robot.xarm.driver import XArmRobot

__all__ = [
    "XArmConfig",
    "XArmConnectionError",
    "XArmControllerError",
    "XArmEmergencyStopError",
    "XArmError",
    "XArmGripperError",
    "XArmLimitError",
    "XArmNotReadyError",
    "XArmParameterError",
    "XArmRobot",
    "XArmTimeoutError",
]
