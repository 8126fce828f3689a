"""The xArm controller's own limits: reduced mode with the workspace box, fence, collisions.

The software checks every pose against the workspace box before sending it; these settings make
the controller enforce the same box by itself, so a bug above the driver cannot leave it:

* ``set_reduced_tcp_boundary([x_max, x_min, y_max, y_min, z_max, z_min])`` in whole mm (the SDK
  rounds with ``int``; the box is shrunk inward to whole mm so the controller's box never exceeds
  the configured one), ``set_reduced_max_tcp_speed(mm/s)``, then ``set_reduced_mode(True)``
  (the reduced settings take effect only when it is switched on after them);
  with configured joint ranges also ``set_reduced_joint_range([j1_min, j1_max, …, j6_max],
  is_radian=False)``, the radians of the config turned into degrees here;
* ``set_fence_mode(True)`` (the boundary is enforced), ``set_collision_sensitivity(0–5)``,
  ``set_self_collision_detection(True)`` and ``set_collision_tool_model(9)`` (the Gripper G2).

:func:`read_back` compares ``get_reduced_states()`` with what was asked —
``[reduced_on, boundary(6), max_tcp_speed, max_joint_speed, joint_ranges, fence_on, rebound]``
on firmware > 1.2.11, asked in degrees (``is_radian=False``; the SDK rounds the ranges to
0.01°) — and raises :class:`XArmLimitsMismatchError` naming the first difference. The SDK clips
a joint range to the arm's own before sending it, so a configured range wider than the arm's
reads back different and is refused too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from covillm.robot.xarm.codes import XArmError, check
from covillm.robot.xarm.config import XArmConfig
from covillm.robot.xarm.units import mm

GRIPPER_G2_TOOL_MODEL = 9
"""``set_collision_tool_model`` type of the xArm Gripper G2."""

JOINT_RANGE_TOL_DEG = 0.011
"""Read-back tolerance of a joint range limit: the SDK reports them rounded to 0.01°."""

ONLY_CHECK_FIRMWARE = (1, 11, 100)
"""Firmware from which ``set_only_check_type`` checks a motion without moving."""


class XArmLimitsMismatchError(XArmError):
    """The controller's limits read back differ from the configured ones: nothing may move."""

    def __init__(self, detail: str) -> None:
        super().__init__(0, "get_reduced_states", "controller limits differ from the config",
                         detail)


@dataclass(frozen=True)
class ControllerLimits:
    """What the controller is told, in the SDK's units (mm, mm/s)."""

    boundary_mm: tuple[int, int, int, int, int, int]
    max_tcp_speed_mm_s: int
    collision_sensitivity: int
    tool_model: int = GRIPPER_G2_TOOL_MODEL
    joint_ranges_deg: tuple[float, ...] | None = None
    """``(j1_min, j1_max, …, j6_min, j6_max)`` in degrees, or ``None`` (not set)."""

    @classmethod
    def from_config(cls, config: XArmConfig) -> ControllerLimits:
        lo, hi = config.workspace_min, config.workspace_max
        b = (math.floor(mm(hi[0])), math.ceil(mm(lo[0])), math.floor(mm(hi[1])),
             math.ceil(mm(lo[1])), math.floor(mm(hi[2])), math.ceil(mm(lo[2])))
        joints = None if config.joint_ranges is None else tuple(
            math.degrees(v) for pair in config.joint_ranges for v in pair)
        return cls(b, max(1, math.floor(mm(config.speed_max))), config.collision_sensitivity,
                   joint_ranges_deg=joints)


def apply_limits(api: Any, limits: ControllerLimits) -> None:
    """Send the limits (see the module docstring); each non-zero code raises."""
    check(api.set_reduced_tcp_boundary(list(limits.boundary_mm)), "set_reduced_tcp_boundary", api)
    check(api.set_reduced_max_tcp_speed(limits.max_tcp_speed_mm_s), "set_reduced_max_tcp_speed",
          api)
    if limits.joint_ranges_deg is not None:
        check(api.set_reduced_joint_range(list(limits.joint_ranges_deg), is_radian=False),
              "set_reduced_joint_range", api)
    check(api.set_reduced_mode(True), "set_reduced_mode(True)", api)
    check(api.set_fence_mode(True), "set_fence_mode(True)", api)
    check(api.set_collision_sensitivity(limits.collision_sensitivity),
          "set_collision_sensitivity", api)
    check(api.set_self_collision_detection(True), "set_self_collision_detection(True)", api)
    check(api.set_collision_tool_model(limits.tool_model), "set_collision_tool_model", api)


def read_back(api: Any, limits: ControllerLimits) -> str:
    """Compare the controller's reduced states with ``limits``; a one-line summary if equal."""
    code, states = api.get_reduced_states(is_radian=False)
    check(code, "get_reduced_states", api)
    if not states or len(states) < 3:
        raise XArmLimitsMismatchError(f"get_reduced_states returned {states!r}")
    if not states[0]:
        raise XArmLimitsMismatchError("reduced mode is off")
    got = [round(float(v)) for v in states[1]]
    if got != list(limits.boundary_mm):
        raise XArmLimitsMismatchError(
            f"TCP boundary {got} mm, configured {list(limits.boundary_mm)} mm")
    speed = float(states[2])
    if abs(speed - limits.max_tcp_speed_mm_s) > 1.0:
        raise XArmLimitsMismatchError(
            f"reduced TCP speed {speed:g} mm/s, configured {limits.max_tcp_speed_mm_s} mm/s")
    if limits.joint_ranges_deg is not None:
        _check_joint_ranges(states, limits.joint_ranges_deg)
    if len(states) > 5 and not states[5]:
        raise XArmLimitsMismatchError("fence mode (safety boundary) is off")
    joints = "" if limits.joint_ranges_deg is None else ", joint ranges as configured"
    return (f"reduced mode on, TCP box {list(limits.boundary_mm)} mm, "
            f"{limits.max_tcp_speed_mm_s} mm/s{joints}, fence on")


def _check_joint_ranges(states: Any, want: tuple[float, ...]) -> None:
    """The read-back joint ranges (``states[4]``, degrees, J1 min, J1 max, …) equal ``want``."""
    got = states[4] if len(states) > 4 else None
    if not isinstance(got, list | tuple) or len(got) < len(want):
        raise XArmLimitsMismatchError(
            f"the controller reports no joint ranges ({got!r}): firmware 1.2.11 or older?")
    for k in range(0, len(want), 2):
        lo, hi = float(got[k]), float(got[k + 1])
        if abs(lo - want[k]) > JOINT_RANGE_TOL_DEG or abs(hi - want[k + 1]) > JOINT_RANGE_TOL_DEG:
            raise XArmLimitsMismatchError(
                f"J{k // 2 + 1} range [{lo:g}, {hi:g}]°, configured "
                f"[{want[k]:.2f}, {want[k + 1]:.2f}]° (the SDK clips to the arm's own range)")


def supports_only_check(api: Any) -> bool:
    """Whether the firmware checks a path without moving (``set_only_check_type``)."""
    version = getattr(api, "version_number", None)
    try:
        return tuple(int(v) for v in version[:3]) >= ONLY_CHECK_FIRMWARE  # type: ignore[index]
    except (TypeError, ValueError):
        return False
