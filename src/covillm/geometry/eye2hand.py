"""Eye2Hand: pixel + depth → robot base frame for a camera carried on the flange.

    p_base = T_base_flange · T_flange_camera · p_camera

where ``p_camera`` comes from :meth:`Intrinsics.deproject` and ``T_base_flange`` is the flange pose
the robot reported when the frame was captured.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import transform_point


def camera_to_base(
    p_camera: ArrayLike, T_base_flange: ArrayLike, T_flange_camera: ArrayLike
) -> NDArray[np.float64]:
    """Map camera-frame point(s) into the base frame."""
    T_base_camera = np.asarray(T_base_flange, dtype=float) @ np.asarray(
        T_flange_camera, dtype=float
    )
    return transform_point(T_base_camera, p_camera)


def pixel_to_base(
    intrinsics: Intrinsics,
    pixels: ArrayLike,
    depth_m: ArrayLike,
    T_base_flange: ArrayLike,
    T_flange_camera: ArrayLike,
) -> NDArray[np.float64]:
    """Base-frame points (N, 3) for pixels (N, 2) at depths (N,) metres."""
    return camera_to_base(intrinsics.deproject(pixels, depth_m), T_base_flange, T_flange_camera)
