"""SDK return codes become typed exceptions that carry their meaning."""

from __future__ import annotations

import pytest
from xarm.x3.code import APIState

from covillm.errors import CovillmError
from covillm.robot.base import RobotError, WorkspaceError
from covillm.robot.xarm.codes import (
    CODES,
    XArmConnectionError,
    XArmControllerError,
    XArmEmergencyStopError,
    XArmError,
    XArmGripperError,
    XArmLimitError,
    XArmNotReadyError,
    XArmParameterError,
    XArmTimeoutError,
    check,
    controller_error_text,
    error_for,
)


@pytest.mark.parametrize(
    ("code", "cls", "words"),
    [
        (-1, XArmConnectionError, "not connected"),
        (-2, XArmNotReadyError, "not enabled"),
        (-6, XArmLimitError, "Cartesian limit"),
        (-7, XArmLimitError, "joint limit"),
        (-8, XArmLimitError, "out of range"),
        (-9, XArmEmergencyStopError, "emergency stop"),
        (1, XArmControllerError, "uncleared error"),
        (2, XArmControllerError, "warning"),
        (3, XArmTimeoutError, "timed out"),
        (9, XArmNotReadyError, "not ready"),
        (12, XArmParameterError, "parameter"),
        (100, XArmTimeoutError, "finish"),
        (102, XArmGripperError, "gripper"),
    ],
)
def test_code_maps_to_class_and_meaning(code: int, cls: type[XArmError], words: str) -> None:
    err = error_for(code, "set_position")
    assert type(err) is cls
    assert isinstance(err, RobotError) and isinstance(err, CovillmError)
    assert err.code == code
    assert words in str(err) and "set_position" in str(err) and str(code) in str(err)


def test_every_sdk_state_is_mapped() -> None:
    sdk_codes = {
        v for k, v in vars(APIState).items() if k.isupper() and isinstance(v, int) and v != 0
    }
    assert sdk_codes <= set(CODES)


def test_limits_are_workspace_errors() -> None:
    assert isinstance(error_for(-6, "set_position"), WorkspaceError)
    assert not isinstance(error_for(-9, "set_position"), WorkspaceError)


def test_modbus_and_unknown_codes() -> None:
    modbus = error_for(0x80 + 2, "set_gripper_g2_position")
    assert isinstance(modbus, XArmGripperError) and "Modbus exception 2" in str(modbus)
    unknown = error_for(4242, "x")
    assert type(unknown) is XArmError and "unknown" in str(unknown)


def test_check_passes_zero_and_raises_otherwise() -> None:
    check(0, "clean_error")
    with pytest.raises(XArmEmergencyStopError, match="emergency stop"):
        check(-9, "set_state(0)")


def test_controller_error_titles_come_from_the_sdk_tables() -> None:
    assert "Kinematic" in controller_error_text(21)
    assert "Collision" in controller_error_text(22)
