"""Depth cameras behind one interface: live D435, recordings, depth images, the twin's sensor."""

from covillm.camera.base import Camera, CameraError, DepthFrame

__all__ = ["Camera", "CameraError", "DepthFrame"]
