"""Frames and the pinhole model: rigid transforms, intrinsics, deprojection, Eye2Hand."""

from covillm.geometry.eye2hand import camera_to_base, pixel_to_base
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import (
    invert,
    make_T,
    rotation_from_rpy,
    rpy_from_rotation,
    transform_point,
)

__all__ = [
    "Intrinsics",
    "camera_to_base",
    "invert",
    "make_T",
    "pixel_to_base",
    "rotation_from_rpy",
    "rpy_from_rotation",
    "transform_point",
]
