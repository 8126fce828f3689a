"""Perception: Algorithm 1 on depth frames.

Denoise with librealsense blocks (:mod:`.denoise`, :mod:`.capture`), then on the filtered
:class:`~covillm.camera.base.DepthFrame`: the background surface (:mod:`.surface`), the binary
mask (:mod:`.mask`), object extraction (:mod:`.extract`), their composition with Eye2Hand
(:mod:`.localize`), the detections file (:mod:`.detections`) and the operator's picture
(:mod:`.overlay`).
"""

from covillm.perception.errors import PerceptionError
from covillm.perception.histogram import histogram_mode
from covillm.perception.localize import (
    DetectionResult,
    Localization,
    localize,
    save_localization,
)
from covillm.perception.overlay import render_overlay, write_overlay
from covillm.perception.planes import Plane
from covillm.perception.surface import Surface, fit_surface

__all__ = [
    "DetectionResult",
    "Localization",
    "PerceptionError",
    "Plane",
    "Surface",
    "fit_surface",
    "histogram_mode",
    "localize",
    "render_overlay",
    "save_localization",
    "write_overlay",
]
