"""The task board's pose in the base frame, and the slots that follow from it.

From the marker. A 4 x 4 ChArUco (:data:`~covillm.calibration.charuco.BOARD_MARKER`) is fixed on
the plate at a known ``T_plate_marker`` (``[board] marker_xy, marker_yaw``: face up, so the
marker's z points into the plate). Seen from flange pose ``i``,

    T_base_plate_i = T_base_flange_i · T_flange_camera · T_camera_marker_i · T_plate_marker⁻¹,

and the estimate is the mean over the views (chordal mean rotation, mean translation). With
``level`` the plate is taken as level (rotation about base z only) and placed so that the
marker's centre lands on the views' mean marker centre ``c̄``: ``t = c̄ − R_z · c_plate``.

From three taught points (the fingertip touched on the plate's origin corner, a point along
its +x edge and a point inside it, all in the base frame): x̂ = (p₁ − p₀)/‖·‖,
ẑ = x̂ × (p₂ − p₀) normalised, ŷ = ẑ × x̂, origin p₀.

Slots: ``T_base_slot = T_base_plate · T_plate_slot`` with ``T_plate_slot`` from the catalog's
positions (:func:`slot_pose`), so no slot coordinate is ever typed by hand.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from covillm.board import (
    BoardError,
    find_slot,
    load_cell_layout,
    slot_pose_base,
    slot_pose_in_plate,
)
from covillm.calibration.charuco import BOARD_MARKER, BoardView
from covillm.calibration.errors import CalibrationError, TooFewPosesError
from covillm.catalog import load_catalog
from covillm.config import CellConfig
from covillm.geometry.transforms import T_from_xyz_rpy, invert, make_T, rotation_from_rpy


def T_plate_marker(config: CellConfig) -> NDArray[np.float64]:
    """The marker frame in the plate frame (face up: marker z = −plate z)."""
    b = config.board
    R = rotation_from_rpy(0.0, 0.0, b.marker_yaw) @ np.diag([1.0, -1.0, -1.0])
    return make_T(R, [b.marker_xy[0], b.marker_xy[1], 0.0])


def marker_center_in_plate(config: CellConfig) -> NDArray[np.float64]:
    return (T_plate_marker(config) @ np.append(BOARD_MARKER.center, 1.0))[:3]


def _mean_pose(Ts: Sequence[NDArray[np.float64]]) -> NDArray[np.float64]:
    R = Rotation.from_matrix(np.array([T[:3, :3] for T in Ts])).mean().as_matrix()
    return make_T(R, np.mean([T[:3, 3] for T in Ts], axis=0))


def level(T: NDArray[np.float64]) -> NDArray[np.float64]:
    """The same pose turned only about base z (keeps the x axis's heading)."""
    yaw = float(np.arctan2(T[1, 0], T[0, 0]))
    return make_T(rotation_from_rpy(0.0, 0.0, yaw), T[:3, 3])


def plate_from_marker(
    views: Sequence[tuple[NDArray[np.float64], BoardView]],
    T_flange_camera: NDArray[np.float64],
    config: CellConfig,
    level_board: bool = True,
) -> tuple[NDArray[np.float64], float]:
    """``T_base_plate`` from marker views ``(T_base_flange, view)``, and the views' spread (m):
    the largest distance between two views' marker centres."""
    if not views:
        raise TooFewPosesError("the board pose needs at least one view of the board marker")
    T_pm_inv = invert(T_plate_marker(config))
    Ts = [T_bf @ T_flange_camera @ v.T_camera_board @ T_pm_inv for T_bf, v in views]
    c = marker_center_in_plate(config)
    centres = np.array([(T @ np.append(c, 1.0))[:3] for T in Ts])
    spread = float(np.max(np.linalg.norm(centres[:, None] - centres[None], axis=2)))
    T = _mean_pose(Ts)
    if level_board:
        # Level about the marker, not the plate corner: a small tilt of the marker's estimate
        # would otherwise swing the far corner by tilt × lever arm.
        T = level(T)
        T[:3, 3] = centres.mean(axis=0) - T[:3, :3] @ c
    return T, spread


def plate_from_points(p_origin: Sequence[float], p_x: Sequence[float],
                      p_plane: Sequence[float]) -> NDArray[np.float64]:
    """``T_base_plate`` from three taught points (see the module docstring)."""
    p0, p1, p2 = (np.asarray(p, dtype=float).reshape(3) for p in (p_origin, p_x, p_plane))
    x = p1 - p0
    if np.linalg.norm(x) < 0.05:
        raise CalibrationError("the +x point must lie at least 50 mm from the origin point")
    x /= np.linalg.norm(x)
    z = np.cross(x, p2 - p0)
    if np.linalg.norm(z) < 0.05 * 0.05:
        raise CalibrationError("the third point must lie off the x edge (at least 50 mm)")
    z /= np.linalg.norm(z)
    if z[2] < 0:
        raise CalibrationError("the third point must lie on the plate's +y side of the x edge")
    return make_T(np.column_stack([x, np.cross(z, x), z]), p0)


def configured_plate(config: CellConfig) -> NDArray[np.float64] | None:
    """``T_base_plate`` from ``[board]``, or ``None`` when it was never measured."""
    b = config.board
    return None if b.xyz is None else T_from_xyz_rpy(b.xyz, b.rpy)


def slot_pose(slot_name: str, config: CellConfig) -> NDArray[np.float64]:
    """``T_base_slot`` from the measured plate pose (the nominal layout of ``data/cell.toml``
    when unmeasured)."""
    T = configured_plate(config)
    try:
        if T is None:
            return slot_pose_base(slot_name, config)
        slot = find_slot(slot_name, load_catalog())
    except BoardError as exc:
        raise CalibrationError(str(exc)) from exc
    return T @ slot_pose_in_plate(slot, load_cell_layout())
