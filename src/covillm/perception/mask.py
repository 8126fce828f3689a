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

Beyond the paper, touching parts of different heights are split at the depth step between them
(:func:`split_at_steps`): pixels where ``max D − min D`` over a ``step_window_px`` window exceeds
``step_split_m`` are cut from the mask, the remaining connected cores become markers, and every
mask pixel goes back to its nearest marker within its own region, so each part keeps its full
outline and only a two-pixel seam between parts is removed. A piece smaller than
``split_min_px`` (at 640x480, scaled like the area gates) loses its marker and rejoins its
neighbour, unless it stands more than 5 mm above every piece it touches: a pin against a gear
stays a part, the lower lobes of one toy or tool (legs, a shaft) do not. Regions without a core
stay whole. Whether any region holds two cores is first decided in each region's own bounding
box (grown by the window, so exactly as on the whole image); only then is the image split.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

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
    raw uint16 image: a quarter of the memory traffic of the float test."""
    x0, y0, x1, y1 = roi_box((depth.shape[0], depth.shape[1]), settings)
    lo, hi = raw_bounds(depth_scale, settings)
    valid = np.zeros(depth.shape, dtype=bool)
    roi = depth[y0:y1, x0:x1]
    if lo <= hi:
        inside = roi >= lo
        inside &= roi <= hi
        valid[y0:y1, x0:x1] = inside
    if not valid.any():
        raise PerceptionError(
            f"no valid depth in the ROI: no pixel lies between d_min {settings.d_min} m and "
            f"d_max {settings.d_max} m (is the camera covered, or the frame empty?)"
        )
    return valid


def kernel_px(size_px: float, focal_px: float, settings: LocalizationSettings) -> int:
    """A length given in pixels at ``reference_focal_px``, at another focal length (odd, ≥ 1)."""
    k = round(size_px * focal_px / settings.reference_focal_px)
    return max(1, k | 1)


def binary_mask(
    height_m: NDArray[np.floating],
    valid: NDArray[np.bool_],
    settings: LocalizationSettings,
    focal_px: float,
) -> NDArray[np.uint8]:
    """``M_b`` as a 0/255 ``uint8`` image (what :func:`cv2.findContours` takes)."""
    above = height_m > settings.h_m
    above &= valid
    mask: NDArray[np.uint8] = above.view(np.uint8) * np.uint8(255)
    if settings.morph_open_px > 0:
        k = kernel_px(settings.morph_open_px, focal_px, settings)
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
        mask = np.asarray(cv2.morphologyEx(mask, cv2.MORPH_OPEN, kernel), dtype=np.uint8)
    return mask


def _top(values: NDArray[np.float64]) -> float:
    return float(np.percentile(values, 95)) if values.size else -np.inf


def _stands_out(
    labels: NDArray[np.int64],
    label: int,
    height_m: NDArray[np.floating],
    boxes: list[tuple[slice, slice] | None],
) -> bool:
    """Whether piece ``label`` is taller than every piece it touches by more than 5 mm (a pin
    against a gear), rather than a lower lobe of a bigger object (a toy's leg)."""
    box = boxes[label - 1]
    assert box is not None
    ys, xs = box
    y0, x0 = max(ys.start - 2, 0), max(xs.start - 2, 0)
    crop = labels[y0 : ys.stop + 2, x0 : xs.stop + 2]
    piece = crop == label
    ring = cv2.dilate(piece.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    top = _top(height_m[y0 : ys.stop + 2, x0 : xs.stop + 2][piece])
    for other in np.unique(crop[ring & ~piece & (crop > 0)]):
        other_box = boxes[int(other) - 1]
        assert other_box is not None
        if top <= _top(height_m[other_box][labels[other_box] == other]) + 0.005:
            return False
    return True


def _core(
    inside: NDArray[np.bool_],
    depth_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    k: int,
    split_m: float,
) -> NDArray[np.bool_]:
    """``inside`` without its pixels where ``max D − min D`` over a k x k window of valid pixels
    exceeds ``split_m`` (float32, as the depth steps are compared)."""
    kernel = np.ones((k, k), np.uint8)
    d32 = depth_m.astype(np.float32)
    near = np.asarray(cv2.erode(np.where(valid, d32, np.float32(np.inf)), kernel), np.float32)
    far = np.asarray(cv2.dilate(np.where(valid, d32, np.float32(0.0)), kernel), np.float32)
    far -= near
    core = far <= np.float32(split_m)  # ¬(step > split), NaN-free: far ≥ 0 or −inf
    core &= inside
    return core


def _box(contour: NDArray[Any]) -> tuple[int, int, int, int]:
    x, y, w, h = cv2.boundingRect(contour)
    return int(x), int(y), int(w), int(h)


def _holds_two_cores(
    mask: NDArray[np.uint8],
    box: tuple[int, int, int, int],
    depth_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    k: int,
    split_m: float,
) -> bool:
    """Whether the mask inside ``box`` (``x, y, w, h``, one region's bounding box) falls into
    two or more cores, computed in the box grown by the window, so exactly as on the whole
    image. Other regions reaching into the box can only make the answer yes, never no."""
    x, y, w, h = box
    rows = slice(max(y - k, 0), min(y + h + k, mask.shape[0]))
    cols = slice(max(x - k, 0), min(x + w + k, mask.shape[1]))
    core = _core(mask[rows, cols] > 0, depth_m[rows, cols], valid[rows, cols], k, split_m)
    return int(cv2.connectedComponents(core.view(np.uint8), connectivity=8)[0]) > 2


def split_at_steps(
    mask: NDArray[np.uint8],
    depth_m: NDArray[np.float64],
    valid: NDArray[np.bool_],
    settings: LocalizationSettings,
    focal_px: float,
    marker_min_px: float,
    height_m: NDArray[np.floating],
) -> NDArray[np.uint8]:
    """``mask`` with a seam cut between parts that meet at a depth step (see module docs)."""
    if settings.step_split_m <= 0:
        return mask
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0:
        return mask
    k = kernel_px(settings.step_window_px, focal_px, settings)
    # Everything below happens in the mask's bounding box grown by the window: every window
    # around a mask pixel lies inside it, so the result is the one on the whole image.
    rows = slice(max(y - k, 0), min(y + h + k, mask.shape[0]))
    cols = slice(max(x - k, 0), min(x + w + k, mask.shape[1]))
    whole = mask
    mask, depth_m = mask[rows, cols], depth_m[rows, cols]
    valid, height_m = valid[rows, cols], height_m[rows, cols]
    outlines = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[0]
    if not any(
        _holds_two_cores(mask, _box(c), depth_m, valid, k, settings.step_split_m)
        for c in outlines
    ):
        return whole  # the common case, decided region by region in its own small box
    n_regions, regions = cv2.connectedComponents(mask, connectivity=8)
    core = _core(mask > 0, depth_m, valid, k, settings.step_split_m)
    n, markers = cv2.connectedComponents(core.view(np.uint8), connectivity=8)
    on = markers > 0
    region_of_marker = np.zeros(n, dtype=np.int64)
    region_of_marker[markers[on]] = regions[on]
    if np.bincount(region_of_marker[1:], minlength=n_regions).max(initial=0) <= 1:
        return whole  # no region holds two markers
    inside = mask > 0
    labels = np.where(inside, n + regions, 0)
    for _ in range(3):  # grow the pieces back; pieces smaller than marker_min_px rejoin
        kept = np.flatnonzero(np.bincount(markers.ravel(), minlength=n)[1:]) + 1
        if np.bincount(region_of_marker[kept], minlength=n_regions).max(initial=0) <= 1:
            return whole
        _, (iy, ix) = ndimage.distance_transform_edt(markers == 0, return_indices=True)
        nearest = markers[iy, ix]
        labels = np.where(region_of_marker[nearest] == regions, nearest, n + regions)
        labels[~inside] = 0
        area = np.bincount(labels[inside], minlength=n + n_regions)[:n]
        boxes = ndimage.find_objects(labels)
        small = [
            m
            for m in kept[area[kept] < marker_min_px]
            if not _stands_out(labels, int(m), height_m, boxes)
        ]
        if not small:
            break
        drop = np.zeros(n, dtype=bool)
        drop[small] = True
        markers[drop[markers]] = 0
    ring = np.ones((3, 3), np.uint8)
    hi = cv2.dilate(labels.astype(np.float32), ring)
    lo = cv2.erode(np.where(labels > 0, labels, np.inf).astype(np.float32), ring)
    seam = (labels > 0) & ((hi != labels) | (lo != labels))
    out = whole.copy()
    out[rows, cols][seam] = 0
    return out


def border_fraction(contour: NDArray[Any], roi: tuple[int, int, int, int]) -> float:
    """Share of an outline's points (N, 2) that lie on the ROI's edge."""
    x0, y0, x1, y1 = roi
    u, v = contour[:, 0], contour[:, 1]
    return float(np.mean((u <= x0) | (u >= x1 - 1) | (v <= y0) | (v >= y1 - 1)))


def drop_border_regions(
    pieces: NDArray[np.uint8],
    regions: NDArray[np.uint8],
    height_m: NDArray[np.floating],
    roi: tuple[int, int, int, int],
    settings: LocalizationSettings,
) -> NDArray[np.uint8]:
    """``pieces`` (the mask after :func:`split_at_steps`) without background that runs along the
    ROI edge.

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
        for c in cv2.findContours(regions, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]
        if border_fraction(c.reshape(-1, 2), roi) > settings.border_max_fraction
    ]
    if not starts:
        return pieces
    _, region_id = cv2.connectedComponents(regions, connectivity=8)
    at_border = {int(region_id[v, u]) for u, v in starts}
    found: dict[int, list[tuple[Any, bool, float]]] = {}
    for c in cv2.findContours(pieces, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]:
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
