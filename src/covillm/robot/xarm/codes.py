"""xarm-python-sdk return codes as typed exceptions that say what went wrong.

Every SDK call returns a code (``APIState`` in ``xarm/x3/code.py``): 0 is success, negative codes
are SDK-side states (not connected, limits, e-stop), positive codes come from the controller
(1 = the controller has an error, whose own number and title live in the SDK's
``ControllerErrorCodeMap``). :func:`check` turns a non-zero code into the matching subclass of
:class:`XArmError`, with the meaning and, for controller errors, the controller's own title.
"""

from __future__ import annotations

from typing import Any

from xarm.core.config.x_code import ControllerError, ControllerWarn, GripperError
from xarm.x3.code import APIState

from covillm.robot.base import RobotError, WorkspaceError


class XArmError(RobotError):
    """An SDK call returned a non-zero code."""

    def __init__(self, code: int, action: str, meaning: str, detail: str = "") -> None:
        self.code, self.action, self.meaning, self.detail = code, action, meaning, detail
        text = f"xArm {action} failed with code {code}: {meaning}"
        super().__init__(f"{text} ({detail})" if detail else text)


class XArmConnectionError(XArmError):
    """No controller at the address, or the link broke or garbled a reply."""


class XArmNotReadyError(XArmError):
    """Motion is not enabled, or the arm is in the wrong mode or state."""


class XArmLimitError(XArmError, WorkspaceError):
    """The controller refused a pose outside its Cartesian, joint or range limits."""


class XArmEmergencyStopError(XArmError):
    """The arm is emergency-stopped."""


class XArmControllerError(XArmError):
    """The controller reports an uncleared error or warning."""


class XArmTimeoutError(XArmError):
    """A reply or a motion did not finish in time."""


class XArmParameterError(XArmError):
    """The SDK or the controller rejected the call's arguments."""


class XArmGripperError(XArmError):
    """The end effector (Gripper G2 over RS-485/Modbus) faulted or is not enabled."""


S = APIState
CODES: dict[int, tuple[type[XArmError], str]] = {
    S.NOT_CONNECTED: (XArmConnectionError, "not connected to the controller"),
    S.NOT_READY: (XArmNotReadyError, "not ready: motion not enabled or state not set"),
    S.API_EXCEPTION: (XArmParameterError, "the SDK call raised, likely a bad argument"),
    S.CMD_NOT_EXIST: (XArmParameterError, "command does not exist on this firmware"),
    S.TCP_LIMIT: (XArmLimitError, "Cartesian limit: pose outside the TCP limits"),
    S.JOINT_LIMIT: (XArmLimitError, "joint limit: a joint angle would leave its range"),
    S.OUT_OF_RANGE: (XArmLimitError, "out of range"),
    S.EMERGENCY_STOP: (XArmEmergencyStopError, "emergency stop is active"),
    S.SERVO_NOT_EXIST: (XArmParameterError, "no joint with this id"),
    S.CONVERT_FAILED: (XArmParameterError, "converting the Blockly program failed"),
    S.RUN_BLOCKLY_EXCEPTION: (XArmControllerError, "running the Blockly program raised"),
    S.HAS_ERROR: (XArmControllerError, "the controller has an uncleared error"),
    S.HAS_WARN: (XArmControllerError, "the controller has an uncleared warning"),
    S.RES_TIMEOUT: (XArmTimeoutError, "the controller's reply timed out"),
    S.RES_LENGTH_ERROR: (XArmConnectionError, "reply had the wrong length"),
    S.CMD_NUM_ERROR: (XArmConnectionError, "reply had the wrong sequence number"),
    S.CMD_PROT_ERROR: (XArmConnectionError, "reply had the wrong protocol flag"),
    S.FUN_ERROR: (XArmConnectionError, "reply does not match the command sent"),
    S.NO_TCP: (XArmConnectionError, "sending to the controller failed"),
    S.STATE_NOT_READY: (XArmNotReadyError, "the arm is not ready to move"),
    S.RET_IS_INVALID: (XArmControllerError, "the result is invalid or execution failed"),
    S.OTHER: (XArmControllerError, "other controller error"),
    S.PARAM_ERROR: (XArmParameterError, "parameter error"),
    S.HOST_ID_ERR: (XArmGripperError, "wrong host id on the end-effector bus"),
    S.MODBUS_BAUD_NOT_SUPPORT: (
        XArmGripperError,
        "the end-effector Modbus baud rate is unsupported",
    ),
    S.MODBUS_BAUD_NOT_CORRECT: (XArmGripperError, "the end-effector Modbus baud rate is wrong"),
    S.MODBUS_ERR_LENG: (XArmGripperError, "end-effector Modbus reply had the wrong length"),
    S.TRAJ_RW_FAILED: (XArmControllerError, "loading or saving a trajectory failed"),
    S.TRAJ_RW_TOUT: (XArmTimeoutError, "loading or saving a trajectory timed out"),
    S.TRAJ_PLAYBACK_TOUT: (XArmTimeoutError, "trajectory playback timed out"),
    S.TRAJ_PLAYBACK_FAILED: (XArmControllerError, "trajectory playback failed"),
    S.SUCTION_CUP_TOUT: (XArmGripperError, "waiting for the suction cup timed out"),
    S.MODE_IS_NOT_CORRECT: (XArmNotReadyError, "the arm is in the wrong mode for this command"),
    S.LINEAR_MOTOR_HAS_FAULT: (XArmControllerError, "the linear track has a fault"),
    S.LINEAR_MOTOR_SCI_IS_LOW: (XArmControllerError, "the linear track's SCI line is low"),
    S.LINEAR_MOTOR_NOT_INIT: (XArmNotReadyError, "the linear track is not initialised"),
    S.WAIT_FINISH_TIMEOUT: (XArmTimeoutError, "waiting for the motion to finish timed out"),
    S.CHECK_FAILED: (XArmTimeoutError, "state checks kept failing while waiting for the motion"),
    S.END_EFFECTOR_HAS_FAULT: (XArmGripperError, "the end effector (gripper) has a fault"),
    S.END_EFFECTOR_NOT_ENABLED: (XArmGripperError, "the end effector (gripper) is not enabled"),
}
"""SDK code → (exception class, meaning). 129–144 are Modbus exceptions (code − 0x80)."""


def controller_error_text(error_code: int) -> str:
    """The SDK's English title for a controller error number (from ``get_err_warn_code``)."""
    return str(ControllerError(error_code).title["en"])


def controller_warn_text(warn_code: int) -> str:
    return str(ControllerWarn(warn_code).title["en"])


def gripper_error_text(error_code: int) -> str:
    return str(GripperError(error_code).title["en"])


def error_for(code: int, action: str, detail: str = "") -> XArmError:
    """The typed exception for a non-zero SDK code."""
    if code in CODES:
        cls, meaning = CODES[code]
    elif 129 <= code <= 144:
        cls, meaning = XArmGripperError, f"end-effector Modbus exception {code - 0x80}"
    else:
        cls, meaning = XArmError, "unknown SDK code"
    return cls(code, action, meaning, detail)


def _controller_detail(code: int, api: Any) -> str:
    """Ask the controller which error/warning it holds; empty if that fails too."""
    try:
        if code in (S.HAS_ERROR, S.HAS_WARN):
            ret, (err, warn) = api.get_err_warn_code()
            if ret == 0 and code == S.HAS_ERROR and err:
                return f"controller error C{err}: {controller_error_text(err)}"
            if ret == 0 and warn:
                return f"controller warning W{warn}: {controller_warn_text(warn)}"
        if code == S.END_EFFECTOR_HAS_FAULT:
            ret, err = api.get_gripper_err_code()
            if ret == 0 and err:
                return f"gripper error {err}: {gripper_error_text(err)}"
    except Exception:  # the SDK raises bare exceptions on a broken link
        return ""
    return ""


def check(code: int, action: str, api: Any = None) -> None:
    """Raise the typed :class:`XArmError` for a non-zero SDK code; with ``api``, ask the
    controller for the error it holds and add its title."""
    if code == 0:
        return
    detail = _controller_detail(code, api) if api is not None else ""
    raise error_for(int(code), action, detail)
