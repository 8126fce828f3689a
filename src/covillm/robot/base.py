"""The robot interface: what the skills, the planner's executor and the loop may ask of an arm.

Poses are ``T_base_flange`` (4x4, metres). Speeds are m/s, gripper widths metres.
The twin's arm and the real xArm 6 both implement it, so callers cannot tell them apart.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from types import TracebackType

import numpy as np
from numpy.typing import NDArray

from covillm.errors import CovillmError


class RobotError(CovillmError):
    """The arm refused or failed a command, or is not connected."""


class WorkspaceError(RobotError):
    """A requested pose lies outside the configured safety box or below the surface."""


class Robot(ABC):
    """A 6-DoF arm with a parallel gripper."""

    @abstractmethod
    def connect(self) -> None:
        """Connect, clear errors and enable motion. Raises :class:`RobotError`."""

    @abstractmethod
    def disconnect(self) -> None:
        """Release the arm. Safe to call twice."""

    @abstractmethod
    def flange_pose(self) -> NDArray[np.float64]:
        """Current ``T_base_flange`` as the controller (or the twin) reports it."""

    @abstractmethod
    def move_to(self, T_base_flange: NDArray[np.float64], speed: float | None = None) -> None:
        """Move the flange to a pose and wait; ``speed`` (m/s) is capped by the config."""

    @abstractmethod
    def set_gripper(self, width: float) -> None:
        """Open or close the gripper to ``width`` metres (0 … 0.084) and wait."""

    @abstractmethod
    def gripper_width(self) -> float:
        """Current finger opening in metres."""

    @abstractmethod
    def stop(self) -> None:
        """Stop all motion now (emergency stop on hardware)."""

    def check_pose(self, T_base_flange: NDArray[np.float64]) -> object:
        """Raise :class:`WorkspaceError` if :meth:`move_to` would refuse the pose, without
        moving. Backends check their box and reach; this default checks nothing."""
        return T_base_flange

    def verify_limits(self) -> str:
        """Read the controller's own limits back; raise :class:`RobotError` if they differ from
        the configuration. Returns a one-line summary. Default: a backend without any."""
        return "no controller-side limits on this backend (its box is checked in software)"

    def open_gripper(self) -> None:
        self.set_gripper(0.084)

    def close_gripper(self, width: float = 0.0) -> None:
        self.set_gripper(width)

    def __enter__(self) -> Robot:
        self.connect()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is not None:
            self.stop()
        self.disconnect()
