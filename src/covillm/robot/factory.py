"""Build the robot backend a configuration asks for.

Only the CLI and benches choose a backend. ``make_robot(config)`` builds the real xArm 6; other
backends (the MuJoCo twin) add themselves with :func:`register_robot` under their own name, so
this module never imports them.
"""

from __future__ import annotations

from collections.abc import Callable

from covillm.config import CellConfig
from covillm.errors import ConfigError
from covillm.robot.base import Robot

RobotBuilder = Callable[[CellConfig], Robot]

_BUILDERS: dict[str, RobotBuilder] = {}


def register_robot(name: str, builder: RobotBuilder) -> None:
    """Make ``make_robot(config, backend=name)`` call ``builder(config)``."""
    _BUILDERS[name] = builder


def _xarm(config: CellConfig) -> Robot:
    from covillm.robot.xarm import XArmConfig, XArmRobot

    return XArmRobot(XArmConfig.from_settings(config.robot))


register_robot("xarm", _xarm)


def make_robot(config: CellConfig, backend: str = "xarm") -> Robot:
    """An unconnected robot of the named backend (default: the real xArm at ``robot.ip``)."""
    try:
        builder = _BUILDERS[backend]
    except KeyError:
        known = ", ".join(sorted(_BUILDERS))
        raise ConfigError(f"unknown robot backend {backend!r} (known: {known})") from None
    return builder(config)


def robot_backends() -> list[str]:
    return sorted(_BUILDERS)
