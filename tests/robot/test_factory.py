"""Backend factory: the real arm by default, others by registration."""

from __future__ import annotations

import pytest

from covillm.config import CellConfig
from covillm.errors import ConfigError
from covillm.robot.factory import make_robot, robot_backends
from covillm.robot.xarm import XArmRobot


def test_default_backend_is_the_unconnected_xarm() -> None:
    config = CellConfig()
    robot = make_robot(config)
    assert isinstance(robot, XArmRobot)
    assert robot.config.ip == config.robot.ip and not robot.connected
    assert "xarm" in robot_backends()


def test_unknown_backend_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="unknown robot backend 'ur5'"):
        make_robot(CellConfig(), backend="ur5")
