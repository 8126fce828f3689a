"""Take one denoised depth image from a camera: a burst of frames through one filter chain.

The temporal filter needs several frames to act, so a capture reads ``burst`` frames, runs every
one through the same :class:`~covillm.perception.denoise.FilterChain` (history reset first: the
burst is one pose), and keeps the last filtered frame as a numpy :class:`DepthFrame`.
"""

from __future__ import annotations

import numpy as np
import pyrealsense2 as rs
from numpy.typing import ArrayLike

from covillm.camera.base import Camera, CameraError, DepthFrame
from covillm.errors import InputError
from covillm.geometry.transforms import as_T
from covillm.perception.denoise import FilterChain


def to_depth_frame(
    frame: rs.depth_frame, camera: Camera, T_base_flange: ArrayLike | None = None
) -> DepthFrame:
    """Copy a librealsense depth frame into a :class:`DepthFrame` with the camera's intrinsics."""
    depth = np.array(np.asanyarray(frame.get_data()), dtype=np.uint16, copy=True)
    T = None if T_base_flange is None else as_T(T_base_flange, "T_base_flange")
    return DepthFrame(
        depth=depth,
        intrinsics=camera.intrinsics,
        timestamp_s=float(frame.get_timestamp()) / 1000.0,
        frame_number=int(frame.get_frame_number()),
        T_base_flange=T,
    )


def capture(
    camera: Camera,
    chain: FilterChain,
    burst: int,
    T_base_flange: ArrayLike | None = None,
    reset: bool = True,
) -> DepthFrame:
    """Read ``burst`` frames from a started ``camera``, filter each, return the last one.

    ``T_base_flange`` is the flange pose while the burst was taken (stored with the frame for
    Eye2Hand). Raises :class:`CameraError` if frames stop arriving or the result holds no depth,
    :class:`InputError` if ``T_base_flange`` is not a rigid 4x4 transform.
    """
    if burst < 1:
        raise CameraError(f"burst must be at least 1 frame, got {burst}")
    try:
        T = None if T_base_flange is None else as_T(T_base_flange, "T_base_flange")
    except ValueError as exc:
        raise InputError(str(exc)) from exc
    if reset:
        chain.reset()
    filtered: rs.depth_frame | None = None
    for arrived in range(burst):
        try:
            raw = camera.read()
        except CameraError as exc:
            raise CameraError(f"only {arrived} of {burst} burst frames arrived: {exc}") from exc
        filtered = chain.process(raw)
    assert filtered is not None
    out = to_depth_frame(filtered, camera, T)
    if not out.depth.any():
        raise CameraError("the captured frame holds no depth (every pixel is 0)")
    return out
