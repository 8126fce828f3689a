"""Depth cameras behind one interface: live D435, recordings, depth images, the twin's sensor.

Only the interface, the software device and the factory load here; the backends
(:mod:`~covillm.camera.realsense`, :mod:`~covillm.camera.recording`,
:mod:`~covillm.camera.images`) load when :func:`make_camera` builds one.
"""

from covillm.camera.base import Camera, CameraError, DepthFrame
from covillm.camera.factory import (
    ImageCameraConfig,
    RealSenseCameraConfig,
    RecordingCameraConfig,
    make_camera,
    register_camera,
)
from covillm.camera.software import (
    D435_BASELINE_M,
    SoftwareDepthCamera,
    SoftwareDepthDevice,
    check_depth_image,
)

__all__ = [
    "D435_BASELINE_M",
    "Camera",
    "CameraError",
    "DepthFrame",
    "ImageCameraConfig",
    "RealSenseCameraConfig",
    "RecordingCameraConfig",
    "SoftwareDepthCamera",
    "SoftwareDepthDevice",
    "check_depth_image",
    "make_camera",
    "register_camera",
]
