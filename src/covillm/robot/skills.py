"""Scan, pick and place/insert, written on the :class:`~covillm.robot.base.Robot` interface only.

All grasps are top-down: the flange z axis points down (``R = Rz(yaw) · Rx(π)``) and the fingers
close along the flange y axis. A part is gripped at a fixed depth below its top (pins: the pads
cover its top 22 mm; gears: fingertips 3 mm above its bottom), so the nominal part pose in the
flange frame is

    T_flange_part = Rx(π) with the part's bottom centre at z_f = L_g − g + H

(L_g flange-to-fingertip length, g grasp depth below the part's top, H the part's height as
staged). A pick closes three times, turning 90° and back in between, so the part is centred
between the fingers on both axes whatever the error of the given position (up to the opening
margin). Placing a part at ``T_base_part*`` means moving the flange to
``T_base_part* · T_flange_part⁻¹``. Insertion: hover ``approach_height`` above the slot, descend
to 3 mm above the opening, then press down slowly to the seat (hole floor, or the gear plate for
shafts), release and retreat. Every target is checked against the surface before it is sent;
the arm itself enforces the workspace box and the speed cap.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from covillm.catalog import Part, load_catalog
from covillm.config import CellConfig
from covillm.geometry.transforms import invert, make_T, rotation_from_rpy
from covillm.robot.base import Robot, RobotError, WorkspaceError

PIN_GRASP_DEPTH = 0.022  # pads cover the top 22 mm of a pin
GEAR_TIP_CLEARANCE = 0.003  # fingertips this far above a gear's bottom face
OPEN_MARGIN = 0.012  # extra opening on each side of a part before closing (m)
ENTRY_HEIGHT = 0.003  # part bottom above the slot opening where the slow press starts
INSERT_SPEED = 0.005  # m/s during the final press
APPROACH_SPEED = 0.03  # m/s between the hover pose and the part / slot
MIN_HOLD_WIDTH = 0.002  # a closed gripper narrower than this holds nothing


def top_down(x: float, y: float, z: float, yaw: float = 0.0) -> NDArray[np.float64]:
    """``T_base_flange`` with the flange at (x, y, z) pointing straight down, turned by ``yaw``."""
    return make_T(rotation_from_rpy(0.0, 0.0, yaw) @ rotation_from_rpy(np.pi, 0.0, 0.0),
                  [x, y, z])


def scan_pose(config: CellConfig) -> NDArray[np.float64]:
    """``T_base_flange`` that puts the camera ``camera_height`` above the surface at ``scan_xy``,
    optical axis straight down: ``T_base_flange = T_base_camera · T_flange_camera⁻¹``.

    The camera's image x axis keeps the heading it has when the flange points straight down.
    """
    r = config.robot
    T_fc = config.extrinsic.T_flange_camera
    R0 = rotation_from_rpy(np.pi, 0.0, 0.0) @ T_fc[:3, :3]
    z = np.array([0.0, 0.0, -1.0])
    x = R0[:, 0] - z * (R0[:, 0] @ z)
    if np.linalg.norm(x) < 1e-6:
        raise WorkspaceError("T_flange_camera looks along the flange x axis; no top-down scan")
    x /= np.linalg.norm(x)
    R_bc = np.column_stack([x, np.cross(z, x), z])
    T_bc = make_T(R_bc, [r.scan_xy[0], r.scan_xy[1], r.surface_z + r.camera_height])
    return T_bc @ invert(T_fc)


def go_to_scan_pose(robot: Robot, config: CellConfig) -> NDArray[np.float64]:
    """Move to :func:`scan_pose`; returns the commanded ``T_base_flange``."""
    T = scan_pose(config)
    robot.move_to(T)
    return T


def grasp_depth(part: Part) -> float:
    """Fingertip depth below the part's top when gripped (m)."""
    if part.category == "gear":
        return part.standing_height - GEAR_TIP_CLEARANCE
    return PIN_GRASP_DEPTH


def T_flange_part(part: Part, config: CellConfig) -> NDArray[np.float64]:
    """Nominal pose of a gripped part (bottom centre, z up, x along the flange x) in the flange."""
    zf = config.robot.gripper_length - grasp_depth(part) + part.standing_height
    return make_T(rotation_from_rpy(np.pi, 0.0, 0.0), [0.0, 0.0, zf])


def open_width(part: Part) -> float:
    return float(min(part.grasp_width + 2 * OPEN_MARGIN, 0.084))


def _flange_for_tip(x: float, y: float, tip_z: float, yaw: float,
                    config: CellConfig) -> NDArray[np.float64]:
    if tip_z < config.robot.surface_z:
        raise WorkspaceError(
            f"fingertips would go below the surface (z = {tip_z:.4f} m < {config.robot.surface_z})"
        )
    return top_down(x, y, tip_z + config.robot.gripper_length, yaw)


def pick(robot: Robot, position_base: Sequence[float] | NDArray[np.float64], part: Part,
         config: CellConfig, yaw: float = 0.0, center: bool = True) -> None:
    """Pick ``part`` standing (pins) or lying (gears) on the surface at ``position_base``.

    ``yaw`` turns the gripper about the vertical; the part ends up held with its x axis along
    the flange x (for a rectangular pin: pass its long side's heading).

    ``center``: closing centres a part only along the closing axis, so an error of the given
    position across it would stay in the grasp and reach the insertion. With ``center`` the
    gripper closes, opens, turns 90° and closes again (centring the part on the other axis by
    sliding it on the table), then turns back for the final grasp.
    Only x and y of ``position_base`` are used: the part's top is taken as surface + its staged
    height from the catalog (more reliable than a depth reading on a small top face).
    Raises :class:`RobotError` when the gripper closes on nothing.
    """
    x, y = float(position_base[0]), float(position_base[1])
    top = config.robot.surface_z + part.standing_height
    r = config.robot
    if robot.gripper_width() < open_width(part):
        robot.set_gripper(open_width(part))
    robot.move_to(_flange_for_tip(x, y, top + r.approach_height, yaw, config))
    robot.set_gripper(open_width(part))
    tip = top - grasp_depth(part)
    robot.move_to(_flange_for_tip(x, y, tip, yaw, config), speed=APPROACH_SPEED)
    robot.close_gripper()
    if center:
        for turn in (np.pi / 2, 0.0):
            robot.set_gripper(open_width(part))
            robot.move_to(_flange_for_tip(x, y, tip, yaw + turn, config), speed=APPROACH_SPEED)
            robot.close_gripper()
    if robot.gripper_width() < MIN_HOLD_WIDTH:
        robot.move_to(_flange_for_tip(x, y, top + r.approach_height, yaw, config))
        raise RobotError(f"grasp of the {part.name} at ({x:.3f}, {y:.3f}) m closed on nothing")
    robot.move_to(_flange_for_tip(x, y, top + r.approach_height, yaw, config),
                  speed=APPROACH_SPEED)


def seat_depth(part: Part) -> float:
    """How far below the slot pose the part's bottom ends up when seated (m)."""
    slot = load_catalog().slot_of(part)
    return 0.0 if slot.kind == "shaft" else load_catalog().board.hole_depth


def place(robot: Robot, T_base_slot: NDArray[np.float64], part: Part,
          config: CellConfig) -> None:
    """Insert the held ``part`` into the slot at ``T_base_slot`` and release it.

    The part was gripped with its x axis along the flange x (see :func:`pick`); it is placed with
    that axis along the slot's x axis.

    Hover ``approach_height`` above the opening, descend to :data:`ENTRY_HEIGHT`, press slowly
    to the seat, open the gripper, retreat straight up.
    """
    T_fp = T_flange_part(part, config)
    T_pf = invert(T_fp)
    z_axis = np.asarray(T_base_slot)[:3, 2]
    r = config.robot

    def flange_at(height: float) -> NDArray[np.float64]:
        T_part = np.array(T_base_slot, dtype=float)
        T_part[:3, 3] = T_part[:3, 3] + z_axis * height
        T = T_part @ T_pf
        tip_z = T[2, 3] - r.gripper_length
        if tip_z < r.surface_z:
            raise WorkspaceError(f"place would put the fingertips below the surface ({tip_z:.4f})")
        return T

    robot.move_to(flange_at(r.approach_height))
    robot.move_to(flange_at(ENTRY_HEIGHT), speed=APPROACH_SPEED)
    robot.move_to(flange_at(-seat_depth(part)), speed=INSERT_SPEED)
    robot.set_gripper(min(robot.gripper_width() + 2 * OPEN_MARGIN, 0.084))
    robot.move_to(flange_at(r.approach_height), speed=APPROACH_SPEED)


insert = place
