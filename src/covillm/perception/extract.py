"""Algorithm 1, step 3: object regions from the binary mask.

For every outer contour ``c`` of ``M_b`` (:func:`cv2.findContours`):

    A = area(c),  (w, h) = boundingRect(c),  α = max(w, h) / (min(w, h) + ε)
    keep c  iff  A_min·s ≤ A ≤ A_max·s  and  α ≤ α_max

The area gates are given for the 640x480 D435 (``reference_focal_px`` = 384 px) and scale with
``s = fx·fy / reference_focal_px²``: a part's image area grows with the square of the focal
length, so the gates mean the same physical size at the same distance at any resolution. A region
with more than ``border_max_fraction`` of its outline on the ROI edge is dropped (as whole
regions are before splitting, see :mod:`.mask`).

``M_obj`` is the filled contour (:func:`cv2.drawContours`). Two centroids:

* ``contour`` (the paper): ``(c_x, c_y)`` from the contour moments, ``z = median D[M_obj]``.
* ``top``: the top face, ``T = {p ∈ M_obj : height(p) ≥ h_top − top_band_m}`` with ``h_top``
  the 95th percentile of the heights in ``M_obj``; ``(c_x, c_y)`` is the mean pixel of ``T`` and
  ``z = median D[T]``. Away from the optical axis the camera sees a tall part's side as well as
  its top, which pulls the contour's centroid toward the image centre; the top face does not move.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.mask import border_fraction, metres, outer_contours

EPS = 1e-6
"""ε of the aspect ratio."""


@dataclass(frozen=True)
class ObjectRegion:
    """One accepted contour with its centroid, depth and size."""

    contour: NDArray[np.int32]
    """Outline, (N, 2) pixel coordinates ``(u, v)``."""
    area_px: float
    bbox: tuple[int, int, int, int]
    """``x, y, w, h`` of the bounding rectangle."""
    pixel: tuple[float, float]
    depth_m: float
    height_m: float
    """Top of the object above the surface (95th percentile of its heights)."""


def percentile95(values: NDArray[np.floating]) -> np.floating:
    """``np.percentile(values, 95)`` (linear method), bit for bit, from one partial sort:
    virtual index ``i = (n − 1)·0.95``, ``a, b`` the values at ``⌊i⌋`` and ``⌊i⌋ + 1`` (the
    smallest value above position ``⌊i⌋`` of the partition), and numpy's two-sided
    interpolation with ``g = i − ⌊i⌋``."""
    n = values.size
    vi = (n - 1) * 0.95
    lo = min(int(np.floor(vi)), n - 1)
    g = vi - lo
    part = np.partition(values, lo)
    a = part[lo]
    b = part[lo + 1 :].min() if lo + 1 < n else a
    d = b - a
    return b - d * (1 - g) if g >= 0.5 else a + d * g


def median(values: NDArray[np.floating]) -> np.floating:
    """``np.median(values)`` bit for bit (finite values): the middle one or the mean of two
    (the lower one the largest value below the partition's middle)."""
    n = values.size
    k = n // 2
    if n % 2:
        return np.partition(values, k)[k]
    part = np.partition(values, (k - 1, k))  # the two middle values from one partition
    return (part[k - 1] + part[k]) / 2


def median_depth(depth: NDArray[Any], depth_scale: float) -> float:
    """``median(depth·depth_scale)`` in metres, bit for bit :func:`median` of the float64 depths
    (:func:`~covillm.perception.mask.metres`), taken on the raw values themselves: ``r ↦
    r·scale`` keeps the order, so the middle raw values are the middle depths; only they are
    scaled (one partition of the uint16 values, no float64 copy)."""
    if depth.dtype != np.uint16:
        return float(median(metres(depth, depth_scale)))
    n = depth.size
    k = n // 2
    if n % 2:
        return float(np.partition(depth, k)[k]) * depth_scale
    part = np.partition(depth, (k - 1, k))  # the two middle values from one partition
    return (float(part[k - 1]) * depth_scale + float(part[k]) * depth_scale) / 2


def contour_mask(contour: NDArray[np.int32], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """``M_obj``: the filled contour (N, 2) as a boolean image of ``shape``."""
    out = np.zeros(shape, dtype=np.uint8)
    cv2.drawContours(out, [contour.reshape(-1, 1, 2)], -1, 1, thickness=cv2.FILLED)
    return out.astype(bool)


def area_scale(intrinsics: Intrinsics, settings: LocalizationSettings) -> float:
    """``s = fx·fy / reference_focal_px²``, the factor the pixel-area gates are multiplied by."""
    return intrinsics.fx * intrinsics.fy / settings.reference_focal_px**2


def extract_objects(
    mask: NDArray[np.uint8],
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    height_m: NDArray[np.floating],
    intrinsics: Intrinsics,
    settings: LocalizationSettings,
    roi: tuple[int, int, int, int],
    depth_scale: float = 1.0,
    contours: Sequence[NDArray[np.int32]] | None = None,
) -> list[ObjectRegion]:
    """The regions of ``mask`` that pass the gates, in the order OpenCV returns them;
    ``D = depth·depth_scale`` (metres, or raw units with their scale). ``contours``, the outer
    contours of ``mask`` (:func:`~covillm.perception.mask.outer_contours`), are found unless
    given."""
    s = area_scale(intrinsics, settings)
    a_min, a_max = settings.area_min_px * s, settings.area_max_px * s
    if contours is None:
        contours = outer_contours(mask)
    regions = []
    for c in contours:
        area = float(cv2.contourArea(c))
        x, y, w, h = cv2.boundingRect(c)
        aspect = max(w, h) / (min(w, h) + EPS)
        if not (a_min <= area <= a_max and aspect <= settings.aspect_max):
            continue
        pts = c.reshape(-1, 2)
        clear = x > roi[0] and y > roi[1] and x + w < roi[2] and y + h < roi[3]
        if not clear and border_fraction(pts, roi) > settings.border_max_fraction:
            continue  # (an outline clear of the ROI edge has no point on it)
        crop = np.zeros((h, w), dtype=np.uint8)
        cv2.drawContours(crop, [c], -1, 1, thickness=cv2.FILLED, offset=(-x, -y))
        inside = crop.view(np.bool_) & valid[y : y + h, x : x + w]  # crop holds 0 / 1
        depth_box = depth[y : y + h, x : x + w]
        height_box = height_m[y : y + h, x : x + w]
        heights = height_box[inside]
        if heights.size == 0:
            continue
        h_top = float(percentile95(heights))
        if settings.centroid == "top":
            top = inside & (height_box >= h_top - settings.top_band_m)
            m = cv2.moments(top.view(np.uint8), binaryImage=True)  # exact integer sums
            pixel = (m["m10"] / m["m00"] + x, m["m01"] / m["m00"] + y)
            z = median_depth(depth_box[top], depth_scale)
        else:
            m = cv2.moments(c)
            if m["m00"] > 0:
                pixel = (m["m10"] / m["m00"], m["m01"] / m["m00"])
            else:
                pixel = (float(pts[:, 0].mean()), float(pts[:, 1].mean()))
            z = median_depth(depth_box[inside], depth_scale)
        regions.append(
            ObjectRegion(
                contour=pts.astype(np.int32, copy=False),
                area_px=area,
                bbox=(x, y, w, h),
                pixel=pixel,
                depth_m=z,
                height_m=h_top,
            )
        )
    return regions
