"""A detection's geometric signature, measured on its top face in metres.

For a detection with outline ``M_obj`` and heights ``h`` above the surface or support under it:

    T      = {p ∈ M_obj : h(p) ≥ h_top − band},  h_top = 95th percentile of h on M_obj,
             band = max(2·top_band_m, 3 mm)          (the top face, a gear's bore left out)
    s      = z / f                                    metres per pixel at the top's depth z
    area   = |T| · s_x · s_y                          (m²)
    L, W   = sides of the smallest rotated rectangle around T's outer outline, · s   (m)
    circ   = 4π·A_o / P²   (A_o, P: area and perimeter of T's outer outline; 1 for a disc)
    aspect = L / W
    hu     = −sign(η)·log10|η| of the 7 Hu moments of T (rotation, scale invariant)
    radial = std(r) / √(|T|/π), r: distances of the outer outline's pixels from T's centroid
             (+½ px); about 0.05 for a disc, 0.15 or more for a rectangle (corners)
    pixel  = s                                        (m per pixel: what a one-pixel error costs)
    height = h_top                                    (m above the support or the table)

``radial`` and ``pixel`` are NaN in signatures stored before they were measured; the matcher
(:mod:`.match`) then leaves ``radial`` out and assumes :data:`NOMINAL_PIXEL_M`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from covillm.perception.localize import DetectionResult, Localization

_BAND_MIN_M = 0.003
NOMINAL_PIXEL_M = 0.0009
"""Metres per pixel at a standing pin's top from the scan pose (D435, 640 px wide), for old
signatures that did not record it."""


@dataclass(frozen=True)
class Signature:
    """What the memory keeps of one part (metres, dimensionless shape numbers)."""

    area_m2: float
    length_m: float
    width_m: float
    height_m: float
    circularity: float
    aspect: float
    hu: tuple[float, ...]
    radial: float = math.nan
    pixel_m: float = math.nan

    def to_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["hu"] = list(self.hu)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, object]) -> Signature:
        hu = data["hu"]
        assert isinstance(hu, list | tuple)
        return cls(
            area_m2=float(data["area_m2"]),  # type: ignore[arg-type]
            length_m=float(data["length_m"]),  # type: ignore[arg-type]
            width_m=float(data["width_m"]),  # type: ignore[arg-type]
            height_m=float(data["height_m"]),  # type: ignore[arg-type]
            circularity=float(data["circularity"]),  # type: ignore[arg-type]
            aspect=float(data["aspect"]),  # type: ignore[arg-type]
            hu=tuple(float(v) for v in hu),
            radial=float(data.get("radial", math.nan)),  # type: ignore[arg-type]
            pixel_m=float(data.get("pixel_m", math.nan)),  # type: ignore[arg-type]
        )

    @property
    def pixels_across(self) -> float:
        """``√area / s``: how many pixels the top face spans (its measurement's resolution)."""
        s = self.pixel_m if math.isfinite(self.pixel_m) and self.pixel_m > 0 else NOMINAL_PIXEL_M
        return math.sqrt(max(self.area_m2, 0.0)) / s


def signature(det: DetectionResult, loc: Localization, top_band_m: float = 0.002) -> Signature:
    """The signature of ``det`` in ``loc`` (see module docs)."""
    x, y, w, h = cv2.boundingRect(det.contour.reshape(-1, 1, 2))
    crop = np.zeros((h, w), dtype=np.uint8)
    cv2.drawContours(crop, [det.contour.reshape(-1, 1, 2)], -1, 1, cv2.FILLED, offset=(-x, -y))
    heights = loc.height_m[y : y + h, x : x + w]
    inside = (crop > 0) & np.isfinite(heights)
    band = max(2 * top_band_m, _BAND_MIN_M)
    top = (inside & (heights >= det.height_m - band)).astype(np.uint8)
    if not top.any():
        top = inside.astype(np.uint8)
    intr = loc.frame.intrinsics
    sx, sy = det.depth_m / intr.fx, det.depth_m / intr.fy
    s = math.sqrt(sx * sy)
    outlines = cv2.findContours(top, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]
    outer = max(outlines, key=cv2.contourArea)
    (_, _), (a, b), _ = cv2.minAreaRect(outer)
    length, width = max(a, b) + 1.0, min(a, b) + 1.0  # pixel centres to pixel edges
    perimeter = cv2.arcLength(outer, True) + math.pi  # the same half-pixel all around
    area_outer = cv2.contourArea(outer) + perimeter / 2
    ys, xs = np.nonzero(top)
    ring = outer.reshape(-1, 2)
    r = np.hypot(ring[:, 0] - xs.mean(), ring[:, 1] - ys.mean()) + 0.5
    radial = float(r.std() / math.sqrt(len(xs) / math.pi))
    hu = cv2.HuMoments(cv2.moments(top, binaryImage=True)).ravel()
    hu_log = tuple(float(-math.copysign(1.0, v) * math.log10(abs(v))) if v else 0.0 for v in hu)
    return Signature(
        area_m2=float(top.sum()) * sx * sy,
        length_m=length * s,
        width_m=width * s,
        height_m=float(det.height_m),
        circularity=float(min(1.0, 4 * math.pi * area_outer / perimeter**2)),
        aspect=float(length / width),
        hu=hu_log,
        radial=radial,
        pixel_m=s,
    )


def signatures(loc: Localization, top_band_m: float = 0.002) -> dict[int, Signature]:
    """Detection id → signature, for every detection of ``loc``."""
    return {d.id: signature(d, loc, top_band_m) for d in loc.detections}
