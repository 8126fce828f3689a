"""SI ⇄ xarm-python-sdk units: metres ⇄ millimetres, radians ⇄ degrees, poses ⇄ 4x4 transforms.

The SDK's Cartesian pose is ``[x, y, z, roll, pitch, yaw]`` in mm and degrees, base frame, with
fixed-axis roll-pitch-yaw ``R = Rz(yaw) · Ry(pitch) · Rx(roll)`` — the convention of
:func:`~covillm.geometry.transforms.rotation_from_rpy`. Nothing else in the package sees SDK units.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from covillm.geometry.transforms import make_T, rotation_from_rpy, rpy_from_rotation

MM_PER_M = 1000.0


def mm(metres: float) -> float:
    return float(metres) * MM_PER_M


def metres(millimetres: float) -> float:
    return float(millimetres) / MM_PER_M


def sdk_pose_from_T(T_base_flange: ArrayLike) -> list[float]:
    """``[x, y, z]`` mm and ``[roll, pitch, yaw]`` degrees of a 4x4 pose."""
    T = np.asarray(T_base_flange, dtype=float)
    roll, pitch, yaw = rpy_from_rotation(T[:3, :3])
    return [mm(v) for v in T[:3, 3]] + [math.degrees(a) for a in (roll, pitch, yaw)]


def T_from_sdk_pose(pose: Sequence[float]) -> NDArray[np.float64]:
    """4x4 pose (m) from the SDK's ``[x, y, z, roll, pitch, yaw]`` (mm, degrees)."""
    if len(pose) < 6:
        raise ValueError(f"an xArm pose has 6 values, got {len(pose)}")
    x, y, z, roll, pitch, yaw = (float(v) for v in pose[:6])
    R = rotation_from_rpy(math.radians(roll), math.radians(pitch), math.radians(yaw))
    return make_T(R, [metres(x), metres(y), metres(z)])
