"""Pre-flight check of a cell: one line per item, through the Camera and Robot interfaces.

Items, in order (a failed one does not stop the others unless it must):

1. ``camera``: the stream starts and delivers a frame of the configured size; a configured
   intrinsics override agrees with the device's within 1 px; colour is there when configured.
2. ``arm``: it connects, enables and reports its flange pose.
3. ``arm limits``: the controller's own limits read back as configured (the xArm's reduced mode;
   backends without controller limits say so).
4. ``calibration``: ``[extrinsic]`` has a calibration date later than ``camera.mount_changed_at``
   and its AX = XB residual is under ``max_residual_mm`` / ``max_residual_deg``.
5. ``board``: ``[board]`` holds a measured pose and the scan pose is reachable.
6. ``extrinsic``: the board marker seen from a few poses with the configured extrinsic lands in
   one place: any two views' marker centres agree within ``max_spread_mm``, and with the
   configured board pose when there is one. A wrong extrinsic ``X·E`` moves the marker by
   ``R_base_camera_i · ((R_E − I) p + t_E)`` in view ``i`` (``p`` the marker in the camera frame,
   ~0.3 m away), a vector that turns with the camera, so views 25° apart disagree.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime

import numpy as np

from covillm.calibration.board_pose import configured_plate, marker_center_in_plate
from covillm.calibration.procedure import board_auto
from covillm.camera.base import Camera
from covillm.config import CellConfig
from covillm.errors import CovillmError
from covillm.robot import skills
from covillm.robot.base import Robot


@dataclass(frozen=True)
class CheckItem:
    name: str
    ok: bool
    detail: str

    def line(self) -> str:
        return f"{'ok  ' if self.ok else 'FAIL'} {self.name:<12} {self.detail}"


def _utc(t: datetime) -> datetime:
    return t if t.tzinfo is not None else t.replace(tzinfo=UTC)


def check_camera(camera: Camera, config: CellConfig) -> CheckItem:
    c = config.camera
    try:
        with camera:
            camera.read()
            K = camera.intrinsics
            colour = camera.read_colour()
    except CovillmError as exc:
        return CheckItem("camera", False, str(exc))
    if (K.width, K.height) != (c.width, c.height):
        return CheckItem("camera", False, f"streams {K.width}x{K.height}, config asks "
                                          f"{c.width}x{c.height}")
    if c.intrinsics is not None:
        d = max(abs(K.fx - c.intrinsics.fx), abs(K.fy - c.intrinsics.fy),
                abs(K.ppx - c.intrinsics.ppx), abs(K.ppy - c.intrinsics.ppy))
        if d > 1.0:
            return CheckItem("camera", False, f"intrinsics differ from the config by {d:.1f} px")
    if c.colour and colour is None:
        return CheckItem("camera", False, "no colour stream (camera.colour = true)")
    col = "" if colour is None else f", colour {colour.intrinsics.width}x{colour.intrinsics.height}"
    return CheckItem("camera", True, f"depth {K.width}x{K.height} fx {K.fx:.1f}{col}")


def check_calibration(config: CellConfig) -> CheckItem:
    e = config.extrinsic
    if e.calibrated_at is None or e.residual_mm is None or e.residual_deg is None:
        return CheckItem("calibration", False,
                         "[extrinsic] was never calibrated (covillm calibrate hand-eye)")
    mount = config.camera.mount_changed_at
    if mount is not None and _utc(e.calibrated_at) <= _utc(mount):
        return CheckItem("calibration", False, f"calibrated {e.calibrated_at}, before the camera "
                                               f"mount changed ({mount}): calibrate again")
    if e.residual_mm > e.max_residual_mm or e.residual_deg > e.max_residual_deg:
        return CheckItem("calibration", False, f"residual {e.residual_mm:.2f} mm, "
                         f"{e.residual_deg:.2f}° over the limit {e.max_residual_mm} mm, "
                         f"{e.max_residual_deg}°")
    return CheckItem("calibration", True, f"{e.method}, {e.calibrated_at}, residual "
                     f"{e.residual_mm:.2f} mm {e.residual_deg:.2f}°")


def check_extrinsic(robot: Robot, camera: Camera, config: CellConfig,
                    n_views: int = 4) -> CheckItem:
    try:
        run = board_auto(robot, camera, config, n_views, max_angle_deg=25.0)
    except CovillmError as exc:
        return CheckItem("extrinsic", False, str(exc))
    limit = config.extrinsic.max_spread_mm
    spread = run.spread_m * 1000
    detail = f"marker seen from {len(run.views)} poses agrees within {spread:.2f} mm"
    T_cfg = configured_plate(config)
    if T_cfg is not None:
        c = np.append(marker_center_in_plate(config), 1.0)
        off = float(np.linalg.norm((run.T_base_plate @ c)[:3] - (T_cfg @ c)[:3])) * 1000
        detail += f", {off:.2f} mm from the configured board"
        spread = max(spread, off)
    if len(run.views) < 2:
        return CheckItem("extrinsic", False, detail + " (needs 2 views or more)")
    return CheckItem("extrinsic", spread <= limit, detail + f" (limit {limit} mm)")


def preflight(config: CellConfig, camera: Camera, robot: Robot) -> list[CheckItem]:
    """Every item's result (see the module docstring)."""
    items = [check_camera(camera, config)]
    try:
        robot.connect()
        T = robot.flange_pose()
        items.append(CheckItem("arm", True, "connected, enabled, flange at "
                               + ", ".join(f"{v * 1000:.0f}" for v in T[:3, 3]) + " mm"))
    except CovillmError as exc:
        items.append(CheckItem("arm", False, str(exc)))
        return items
    try:
        items.append(CheckItem("arm limits", True, robot.verify_limits()))
    except CovillmError as exc:
        items.append(CheckItem("arm limits", False, str(exc)))
    items.append(check_calibration(config))
    try:
        robot.check_pose(skills.scan_pose(config))
        scan = "scan pose reachable"
        scan_ok = True
    except CovillmError as exc:
        scan, scan_ok = f"scan pose: {exc}", False
    if config.board.xyz is None:
        items.append(CheckItem("board", False, "[board] pose never measured "
                               "(covillm calibrate board); " + scan))
    else:
        items.append(CheckItem("board", scan_ok, f"measured {config.board.measured_at}; {scan}"))
    if items[0].ok:
        with camera:
            items.append(check_extrinsic(robot, camera, config))
    return items
