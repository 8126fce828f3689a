"""Algorithm 1, step 2: region of interest, valid depths, and the binary object mask.

    M_valid = ROI ∧ (d_min < D < d_max)
    M_b     = M_valid ∧ (height(D) > h_m)                  (height from :mod:`.surface`)

With the paper's constant surface ``height = d_s − D``, so ``M_b = M_valid ∧ (D < d_s − h_m)``.
:func:`valid_mask_raw` gives the same pixels from the raw uint16 image (the depth test is a range
of raw values, :func:`raw_bounds`). Regions with more than ``border_max_fraction`` of their
outline on the ROI edge are background running out of view (a table edge, a robot base, a bin's
rim) and are removed (:func:`drop_border_regions`); a part that only touches the edge stays.

An optional morphological opening (erosion then dilation with an elliptical kernel) removes
specks and one-pixel bridges narrower than the kernel; ``morph_open_px`` is the kernel's width at
640x480 (``reference_focal_px``) and scales with the frame's focal length, so it covers the same
millimetres at any resolution. ``0`` disables the opening.

Parts that touch are split elsewhere: at depth steps in :mod:`.steps`, by shape in
:mod:`.separate`.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import Any, cast

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.perception.errors import PerceptionError


def roi_box(shape: tuple[int, int], settings: LocalizationSettings) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` of the ROI (x1, y1 exclusive); the whole image when unset."""
    height, width = shape
    if settings.roi_px is None:
        return 0, 0, width, height
    x0, y0, x1, y1 = settings.roi_px
    if x1 > width or y1 > height:
        raise PerceptionError(
            f"roi_px {settings.roi_px} reaches outside the {width}x{height} depth image"
        )
    return x0, y0, x1, y1


def valid_mask(depth_m: NDArray[np.float64], settings: LocalizationSettings) -> NDArray[np.bool_]:
    """Pixels of the ROI with a depth in ``(d_min, d_max)``; raises when there are none."""
    x0, y0, x1, y1 = roi_box((depth_m.shape[0], depth_m.shape[1]), settings)
    if (x0, y0, x1, y1) == (0, 0, depth_m.shape[1], depth_m.shape[0]):
        valid = depth_m > settings.d_min
        valid &= depth_m < settings.d_max
    else:
        valid = np.zeros(depth_m.shape, dtype=bool)
        roi = depth_m[y0:y1, x0:x1]
        valid[y0:y1, x0:x1] = (roi > settings.d_min) & (roi < settings.d_max)
    if not valid.any():
        raise PerceptionError(
            f"no valid depth in the ROI: no pixel lies between d_min {settings.d_min} m and "
            f"d_max {settings.d_max} m (is the camera covered, or the frame empty?)"
        )
    return valid


def raw_bounds(depth_scale: float, settings: LocalizationSettings) -> tuple[int, int]:
    """The raw uint16 values ``r`` whose depth ``r·depth_scale`` lies in ``(d_min, d_max)``, as
    an inclusive range ``(lo, hi)`` (``lo > hi`` when none): ``r ↦ float(r)·scale`` is monotone,
    so the floating-point test on the depth is exactly a range test on the raw value."""
    lo = max(int(settings.d_min / depth_scale) - 2, 0)
    while lo <= 65535 and lo * depth_scale <= settings.d_min:
        lo += 1
    hi = min(int(settings.d_max / depth_scale) + 2, 65535)
    while hi >= 0 and hi * depth_scale >= settings.d_max:
        hi -= 1
    return lo, hi


def valid_mask_raw(
    depth: NDArray[np.uint16], depth_scale: float, settings: LocalizationSettings
) -> NDArray[np.bool_]:
    """:func:`valid_mask` of ``depth·depth_scale`` (the same pixels, bit for bit), tested on the
    raw uint16 image: one :func:`cv2.inRange` pass instead of two float comparisons."""
    x0, y0, x1, y1 = roi_box((depth.shape[0], depth.shape[1]), settings)
    lo, hi = raw_bounds(depth_scale, settings)
    valid: NDArray[np.uint8]
    if lo > hi:
        valid = np.zeros(depth.shape, dtype=np.uint8)
    elif (x0, y0, x1, y1) == (0, 0, depth.shape[1], depth.shape[0]):
        valid = np.asarray(cv2.inRange(depth, lo, hi), dtype=np.uint8)  # 0 / 255, one pass
        np.bitwise_and(valid, 1, out=valid)
    else:
        valid = np.zeros(depth.shape, dtype=np.uint8)
        valid[y0:y1, x0:x1] = cv2.inRange(depth[y0:y1, x0:x1], lo, hi)
        np.bitwise_and(valid, 1, out=valid)
    if not cv2.countNonZero(valid):
        raise PerceptionError(
            f"no valid depth in the ROI: no pixel lies between d_min {settings.d_min} m and "
            f"d_max {settings.d_max} m (is the camera covered, or the frame empty?)"
        )
    return valid.view(np.bool_)  # 0 / 1 bytes


def kernel_px(size_px: float, focal_px: float, settings: LocalizationSettings) -> int:
    """A length given in pixels at ``reference_focal_px``, at another focal length (odd, ≥ 1)."""
    k = round(size_px * focal_px / settings.reference_focal_px)
    return max(1, k | 1)


@lru_cache(maxsize=8)
def ellipse(k: int) -> NDArray[np.uint8]:
    """The k x k elliptical structuring element (cached, read-only)."""
    kernel = np.asarray(cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)), dtype=np.uint8)
    kernel.flags.writeable = False
    return kernel


def binary_mask(
    height_m: NDArray[np.floating],
    valid: NDArray[np.bool_],
    settings: LocalizationSettings,
    focal_px: float,
    above: NDArray[np.uint8] | None = None,
    nan_marked: bool = False,
    above_valid: bool = False,
) -> NDArray[np.uint8]:
    """``M_b`` as a 0/255 ``uint8`` image (what :func:`cv2.findContours` takes); ``above``, the
    0/255 image of ``height_m > h_m``, is computed unless given
    (:meth:`~covillm.perception.surface.Surface.raw_above`). ``nan_marked``: ``height_m`` is
    NaN wherever ``valid`` is false (as ``Surface.height_m(..., valid)`` makes it), so the
    comparison alone is ``M_b`` (NaN compares false). ``above_valid``: ``above`` was taken on
    such NaN-marked heights (``Surface.height_m(..., valid, above=...)``), so it is ``M_b``
    itself before the opening."""
    mask: NDArray[np.uint8]
    floating = height_m.dtype in (np.float32, np.float64)
    if above is not None and above_valid:
        mask = above
    elif above is None and nan_marked and floating:  # invalid pixels are NaN: compare false
        mask = np.asarray(
            cv2.compare(height_m, settings.h_m, cv2.CMP_GT), dtype=np.uint8  # type: ignore[call-overload]
        )
    elif above is not None or floating:  # NaN compares false
        if above is None:
            above = cv2.compare(height_m, settings.h_m, cv2.CMP_GT)  # type: ignore[call-overload]
        mask = np.asarray(cv2.multiply(above, valid.view(np.uint8)), dtype=np.uint8)  # 255·{0,1}
    else:
        inside = height_m > settings.h_m
        inside &= valid
        mask = np.asarray(inside.view(np.uint8) * np.uint8(255), dtype=np.uint8)
    if settings.morph_open_px > 0:
        k = kernel_px(settings.morph_open_px, focal_px, settings)
        mask = np.asarray(cv2.morphologyEx(mask, cv2.MORPH_OPEN, ellipse(k)), dtype=np.uint8)
    return mask


def metres(depth: NDArray[Any], depth_scale: float) -> NDArray[np.float64]:
    """``D = depth·depth_scale`` in float64 (``depth`` itself when it is already metres): on a
    crop of the raw image, bit for bit the same crop of the whole image in metres."""
    if depth_scale == 1.0 and depth.dtype == np.float64:
        return depth
    return np.multiply(depth, depth_scale, dtype=np.float64)


def outer_contours(mask: NDArray[np.uint8]) -> Sequence[NDArray[np.int32]]:
    """The outer contours of a 0/255 mask, every outline point (N, 1, 2) kept."""
    found = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]
    return cast(Sequence[NDArray[np.int32]], found)


def border_fraction(contour: NDArray[Any], roi: tuple[int, int, int, int]) -> float:
    """Share of an outline's points (N, 2) that lie on the ROI's edge (0 without counting when
    the outline's bounding box stays clear of the edge)."""
    x0, y0, x1, y1 = roi
    if contour.dtype == np.int32 and len(contour):
        bx, by, bw, bh = cv2.boundingRect(contour)
        if bx > x0 and by > y0 and bx + bw < x1 and by + bh < y1:
            return 0.0
    u, v = contour[:, 0], contour[:, 1]
    return float(np.mean((u <= x0) | (u >= x1 - 1) | (v <= y0) | (v >= y1 - 1)))


def drop_border_regions(
    pieces: NDArray[np.uint8],
    regions: NDArray[np.uint8],
    height_m: NDArray[np.floating],
    roi: tuple[int, int, int, int],
    settings: LocalizationSettings,
    outlines: Sequence[NDArray[Any]] | None = None,
) -> NDArray[np.uint8]:
    """``pieces`` (the mask after :func:`split_at_steps`) without background that runs along the
    ROI edge; ``outlines``, the outer contours of ``regions`` (:func:`outer_contours`), are
    found unless given.

    A region of the unsplit mask ``regions`` is background at the border when more than
    ``border_max_fraction`` of its outline lies on the ROI edge. Inside such a region the pieces
    that themselves run along the edge are removed, and so is every other piece that is not
    taller (95th-percentile height) than them by more than ``step_split_m``: a part standing
    against a table's rim is kept, the slivers of a robot base's side are not.
    """
    if settings.border_max_fraction >= 1.0:
        return pieces
    starts = [
        c[0, 0]
        for c in (outer_contours(regions) if outlines is None else outlines)
        if border_fraction(c.reshape(-1, 2), roi) > settings.border_max_fraction
    ]
    if not starts:
        return pieces
    _, region_id = cv2.connectedComponents(regions, connectivity=8)
    at_border = {int(region_id[v, u]) for u, v in starts}
    found: dict[int, list[tuple[Any, bool, float]]] = {}
    if outlines is None or pieces is not regions:
        outlines = outer_contours(pieces)
    for c in outlines:
        pts = c.reshape(-1, 2)
        rid = int(region_id[pts[0, 1], pts[0, 0]])
        if rid not in at_border:
            continue
        x, y, w, h = cv2.boundingRect(c)
        crop = np.zeros((h, w), dtype=np.uint8)
        cv2.drawContours(crop, [c - np.array([x, y])], -1, 1, thickness=cv2.FILLED)
        inside = (crop > 0) & (pieces[y : y + h, x : x + w] > 0)
        top = float(np.percentile(height_m[y : y + h, x : x + w][inside], 95))
        edge = border_fraction(pts, roi) > settings.border_max_fraction
        found.setdefault(rid, []).append((c, edge, top))
    out = pieces.copy()
    for members in found.values():
        tops = [top for _, edge, top in members if edge]
        background = max(tops) if tops else -np.inf
        for c, edge, top in members:
            if edge or top <= background + settings.step_split_m:
                cv2.drawContours(out, [c], -1, 0, thickness=cv2.FILLED)
    return out
