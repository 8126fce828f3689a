"""Homogeneous rigid transforms.

Naming convention: ``T_a_b`` is the pose of frame *b* expressed in frame *a*, so that a point
``p_b`` in frame *b* maps to ``p_a = T_a_b @ [p_b, 1]``, and ``T_a_c = T_a_b @ T_b_c``.
All translations are in metres, all angles in radians.

Roll-pitch-yaw follows the xArm convention (fixed axes X-Y-Z):
``R = Rz(yaw) Ry(pitch) Rx(roll)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def make_T(R: ArrayLike | None = None, t: ArrayLike | None = None) -> FloatArray:
    """Build a 4x4 transform from a 3x3 rotation ``R`` (default identity) and translation ``t``."""
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = np.asarray(R, dtype=float).reshape(3, 3)
    if t is not None:
        T[:3, 3] = np.asarray(t, dtype=float).reshape(3)
    return T


def invert(T: ArrayLike) -> FloatArray:
    """Inverse of a rigid transform: ``T_b_a = invert(T_a_b)``, using ``R^T`` and ``-R^T t``."""
    T = np.asarray(T, dtype=float)
    R = T[:3, :3]
    t = T[:3, 3]
    return make_T(R.T, -R.T @ t)


def transform_point(T_a_b: ArrayLike, p_b: ArrayLike) -> FloatArray:
    """Map point(s) ``p_b`` (shape (3,) or (N, 3)) from frame *b* into frame *a*."""
    T = np.asarray(T_a_b, dtype=float)
    p = np.asarray(p_b, dtype=float)
    return p @ T[:3, :3].T + T[:3, 3]


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> FloatArray:
    """``R = Rz(yaw) · Ry(pitch) · Rx(roll)`` (fixed-axis X, then Y, then Z)."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_from_rotation(R: ArrayLike) -> tuple[float, float, float]:
    """Inverse of :func:`rotation_from_rpy`; pitch in [-π/2, π/2]. At gimbal lock, roll = 0."""
    R = np.asarray(R, dtype=float)
    pitch = float(np.arcsin(np.clip(-R[2, 0], -1.0, 1.0)))
    if abs(np.cos(pitch)) < 1e-9:
        roll = 0.0
        yaw = float(np.arctan2(-R[0, 1], R[1, 1]))
    else:
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    return roll, pitch, yaw


def T_from_xyz_rpy(xyz: Sequence[float], rpy: Sequence[float]) -> FloatArray:
    """Transform from a position (m) and roll-pitch-yaw (rad)."""
    return make_T(rotation_from_rpy(*rpy), xyz)


def xyz_rpy_from_T(T: ArrayLike) -> tuple[list[float], list[float]]:
    """Position (m) and roll-pitch-yaw (rad) of a transform."""
    T = np.asarray(T, dtype=float)
    return [float(v) for v in T[:3, 3]], list(rpy_from_rotation(T[:3, :3]))


def is_clearly_rigid(T: FloatArray) -> bool:
    """Cheap sufficient test that :func:`as_T` accepts the 4x4 float ``T``: finite, last row
    ``0 0 0 1``, ``R Rᵀ = I`` and ``det R > 0``, on 16 Python floats and with tolerances a
    little tighter than :func:`as_T`'s (half of them), so that passing here means passing there
    (about 10 µs instead of the ~150 µs of NumPy's small-array checks)."""
    (r0, r1, r2, last) = T.tolist()
    if not all(map(math.isfinite, r0 + r1 + r2 + last)):
        return False
    if max(abs(last[0]), abs(last[1]), abs(last[2]), abs(last[3] - 1.0)) > 0.5e-9:
        return False
    rows = (r0[:3], r1[:3], r2[:3])
    for i in range(3):
        for j in range(i, 3):
            dot = rows[i][0] * rows[j][0] + rows[i][1] * rows[j][1] + rows[i][2] * rows[j][2]
            if abs(dot - (i == j)) > 0.5e-5:
                return False
    a, b, c = rows
    det = (
        a[0] * (b[1] * c[2] - b[2] * c[1])
        - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
    )
    return det > 0.0


def as_T(value: ArrayLike, name: str = "transform") -> FloatArray:
    """Validate and return a 4x4 rigid transform (orthonormal rotation, last row 0 0 0 1); the
    common, clearly rigid case is decided by :func:`is_clearly_rigid` alone."""
    T = np.asarray(value, dtype=float)
    if T.shape == (4, 4) and is_clearly_rigid(T):
        return T
    if T.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError(f"{name} has non-finite entries")
    if not np.allclose(T[3], [0, 0, 0, 1], atol=1e-9):
        raise ValueError(f"{name} last row must be [0, 0, 0, 1]")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-5) or np.linalg.det(R) < 0:
        raise ValueError(f"{name} rotation part is not a proper rotation matrix")
    return T
