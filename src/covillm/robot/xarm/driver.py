"""The real xArm 6 with a Gripper G2, through xarm-python-sdk (``XArmAPI``).

Units: this class takes and returns SI (m, rad, ``T_base_flange``) and converts to the SDK's mm
and degrees at each call (:mod:`.units`). Safety checks run *before* any SDK call: a pose outside
the workspace box or below ``surface_z + min_surface_clearance`` raises
:class:`~covillm.robot.base.WorkspaceError`, and a motion command while motion is not enabled (not
connected, or after :meth:`stop`) raises :class:`~covillm.robot.base.RobotError`. Speeds and
accelerations are capped by the config. Every non-zero SDK code becomes a typed
:class:`~covillm.robot.xarm.codes.XArmError`.

The TCP offset is set to zero on connect, so the controller's pose is the flange's. Connect
then sets the controller's own limits (:mod:`.limits`: reduced mode with the workspace box,
fence, collision sensitivity, the G2's tool model), reads them back and refuses to go on if they
differ. Where the firmware supports it, every move is first checked without moving
(``set_only_check_type(1)``; a refusal comes back in ``only_check_result``). The SDK's error and
warning callback marks the arm faulted: the next command raises, which stops the loop.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np
from numpy.typing import NDArray
from xarm.wrapper import XArmAPI

from covillm.geometry.transforms import as_T
from covillm.robot.base import Robot, RobotError, WorkspaceError
from covillm.robot.xarm.codes import (
    XArmConnectionError,
    XArmControllerError,
    XArmLimitError,
    check,
    controller_error_text,
    controller_warn_text,
)
from covillm.robot.xarm.config import GRIPPER_STROKE_M, XArmConfig
from covillm.robot.xarm.limits import (
    ControllerLimits,
    apply_limits,
    read_back,
    supports_only_check,
)
from covillm.robot.xarm.units import T_from_sdk_pose, metres, mm, sdk_pose_from_T


class XArmRobot(Robot):
    """:class:`~covillm.robot.base.Robot` on a UFactory xArm 6 controller at ``config.ip``."""

    def __init__(self, config: XArmConfig | None = None) -> None:
        self.config = config or XArmConfig()
        self._api: Any = None
        self._motion_enabled = False
        self.fault: str | None = None
        self.limits = ControllerLimits.from_config(self.config)
        self.only_check = False

    @property
    def connected(self) -> bool:
        return self._api is not None and bool(self._api.connected)

    @property
    def motion_enabled(self) -> bool:
        return self._motion_enabled and self.connected

    def connect(self) -> None:
        """Open the link, then ``clean_error``, ``motion_enable(True)``, ``set_mode(0)``,
        ``set_state(0)`` (and enable the gripper in position mode)."""
        if not self.connected:
            self._api = None
            try:
                api = XArmAPI(self.config.ip, is_radian=False, do_not_open=True)
                api.connect()
            except Exception as exc:  # the SDK raises bare Exception when nothing answers
                raise XArmConnectionError(
                    -1, "connect", f"no xArm controller answers at {self.config.ip}", str(exc)
                ) from exc
            self._api = api
        api = self._api
        try:
            check(api.clean_error(), "clean_error", api)
            check(api.motion_enable(True), "motion_enable(True)", api)
            if self.config.flange_tcp:
                check(
                    api.set_tcp_offset([0, 0, 0, 0, 0, 0], is_radian=False), "set_tcp_offset", api
                )
            if self.config.controller_limits:
                apply_limits(api, self.limits)
            check(api.set_mode(0), "set_mode(0)", api)
            check(api.set_state(0), "set_state(0)", api)
            if self.config.controller_limits:
                read_back(api, self.limits)
            if self.config.gripper:
                check(api.set_gripper_mode(0), "set_gripper_mode(0)", api)
                check(api.set_gripper_enable(True), "set_gripper_enable(True)", api)
        except RobotError:
            self.disconnect()
            raise
        self.only_check = supports_only_check(api)
        self.fault = None
        api.register_error_warn_changed_callback(self._on_error_warn)
        self._motion_enabled = True

    def _on_error_warn(self, data: dict[str, Any]) -> None:
        """SDK callback (its report thread): a non-zero error or warning faults the arm."""
        err, warn = int(data.get("error_code", 0) or 0), int(data.get("warn_code", 0) or 0)
        if err:
            self.fault = f"controller error C{err}: {controller_error_text(err)}"
        elif warn:
            self.fault = f"controller warning W{warn}: {controller_warn_text(warn)}"
        else:
            return
        self._motion_enabled = False

    def verify_limits(self) -> str:
        """No uncleared error or warning, and the limits read back as configured
        (:func:`.limits.read_back`)."""
        api = self._require_link("get_reduced_states")
        code, (err, warn) = api.get_err_warn_code()
        check(code, "get_err_warn_code", api)
        if err or warn:
            text = (f"controller error C{err}: {controller_error_text(err)}" if err
                    else f"controller warning W{warn}: {controller_warn_text(warn)}")
            raise XArmControllerError(1, "get_err_warn_code", "the arm holds a fault", text)
        return read_back(api, self.limits)

    def disconnect(self) -> None:
        api, self._api, self._motion_enabled = self._api, None, False
        if api is not None:
            with contextlib.suppress(Exception):
                api.disconnect()

    def check_pose(self, T_base_flange: NDArray[np.float64]) -> NDArray[np.float64]:
        """The validated pose, or :class:`WorkspaceError` if it leaves the safety box."""
        try:
            T = as_T(T_base_flange, "T_base_flange")
        except ValueError as exc:
            raise RobotError(str(exc)) from exc
        p = T[:3, 3]
        lo, hi = np.asarray(self.config.workspace_min), np.asarray(self.config.workspace_max)
        for axis, v, a, b in zip("xyz", p, lo, hi, strict=True):
            if not a <= v <= b:
                raise WorkspaceError(
                    f"flange {axis} = {v:.3f} m is outside the workspace [{a:.3f}, {b:.3f}] m"
                )
        floor = self.config.surface_z + self.config.min_surface_clearance
        if p[2] < floor:
            raise WorkspaceError(
                f"flange z = {p[2]:.3f} m is below the surface limit {floor:.3f} m"
            )
        return T

    def _require_motion(self, what: str) -> Any:
        if self.fault is not None:
            raise XArmControllerError(1, what, "the arm reported a fault", self.fault)
        if not self.motion_enabled:
            state = "stopped" if self.connected else "not connected"
            raise RobotError(
                f"xArm {what} refused: motion is not enabled ({state}; call connect())"
            )
        return self._api

    def _require_link(self, what: str) -> Any:
        if not self.connected:
            raise RobotError(f"xArm {what} refused: not connected (call connect())")
        return self._api

    def flange_pose(self) -> NDArray[np.float64]:
        api = self._require_link("get_position")
        code, pose = api.get_position(is_radian=False)
        check(code, "get_position", api)
        return T_from_sdk_pose(pose)

    def move_to(self, T_base_flange: NDArray[np.float64], speed: float | None = None) -> None:
        """Linear move of the flange to the pose, waiting for the end of motion."""
        T = self.check_pose(T_base_flange)
        if speed is not None and not speed > 0:
            raise RobotError(f"speed must be positive, got {speed} m/s")
        v = min(speed or self.config.speed_max, self.config.speed_max)
        api = self._require_motion("move")
        x, y, z, roll, pitch, yaw = sdk_pose_from_T(T)
        kwargs = {"x": x, "y": y, "z": z, "roll": roll, "pitch": pitch, "yaw": yaw,
                  "speed": mm(v), "mvacc": mm(self.config.accel_max), "is_radian": False,
                  "wait": True, "timeout": self.config.move_timeout_s}
        if self.only_check:
            check(api.set_only_check_type(1), "set_only_check_type(1)", api)
            try:
                code = api.set_position(**kwargs)
            finally:
                api.set_only_check_type(0)
            if code != 0:
                raise XArmLimitError(code, "path check (set_only_check_type)",
                                     "the controller refuses this path",
                                     f"only_check_result {api.only_check_result}")
        code = api.set_position(**kwargs)
        check(code, "set_position", api)

    def set_gripper(self, width: float) -> None:
        if not 0.0 <= width <= GRIPPER_STROKE_M:
            raise RobotError(f"gripper width {width} m outside 0 … {GRIPPER_STROKE_M} m")
        api = self._require_motion("gripper")
        code = api.set_gripper_g2_position(
            mm(width),
            speed=mm(self.config.gripper_speed),
            force=self.config.gripper_force,
            wait=True,
            timeout=self.config.gripper_timeout_s,
        )
        check(code, "set_gripper_g2_position", api)

    def gripper_width(self) -> float:
        api = self._require_link("get_gripper_g2_position")
        code, pos = api.get_gripper_g2_position()
        check(code, "get_gripper_g2_position", api)
        return metres(pos)

    def stop(self) -> None:
        """Emergency stop: the controller halts at once; motion stays refused until connect()."""
        self._motion_enabled = False
        if self._api is not None:
            with contextlib.suppress(Exception):
                self._api.emergency_stop()
