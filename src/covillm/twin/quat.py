"""MuJoCo's quaternion of a rotation matrix."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray


def mj_quat(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """The unit quaternion ``(w, x, y, z)`` of the 3x3 rotation ``R`` (``mju_mat2Quat``)."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    return q
