"""Touching parts of different heights, split at the depth step between them.

Beyond the paper (:func:`split_at_steps`): pixels where ``max D − min D`` over a
``step_window_px`` window exceeds ``step_split_m`` are cut from the mask, the remaining
connected cores become markers, and every mask pixel goes back to its nearest marker within
its own region, so each part keeps its full outline and only a two-pixel seam between parts
is removed. A piece smaller than ``split_min_px`` (at 640x480, scaled like the area gates)
loses its marker and rejoins its neighbour, unless it stands more than 5 mm above every piece
it touches: a pin against a gear stays a part, the lower lobes of one toy or tool (legs, a
shaft) do not. So does a piece without a top face (:func:`_has_flat_top`: a tall part's side
seen at an angle, a slope just gentle enough to pass the window test) and a slope that rises
to a taller piece it touches (:func:`_leans_on_taller`: that piece's side). Regions without a core
stay whole. Whether any region holds two cores is first
decided in each region's own bounding box (grown by the window, so exactly as on the whole
image); only then is the image split.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from covillm.config import LocalizationSettings
from covillm.perception.errors import PerceptionError
from covillm.perception.mask import kernel_px, metres, outer_contours
from covillm.perception.separate import top_layer

_SQUARE = np.ones((3, 3), np.uint8)
_SIDE_DROP = 0.25
"""A side face is a slope: its median height lies more than a quarter of its top's height below
its top (dev seeds: sides 0.59–0.69 of their top, a gear's crescent beside a pin 0.78–0.96)."""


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


def _has_flat_top(
    labels: NDArray[np.int64],
    label: int,
    height_m: NDArray[np.floating],
    boxes: list[tuple[slice, slice] | None],
) -> bool:
    """Whether piece ``label`` has a top face: its top layer (:func:`.separate.top_layer`,
    ``h ≥ h_top − max(0.1·h_top, 4 mm)``, holes filled) is at least 3 px wide somewhere (it
    survives a 3x3 erosion). A part's top is flat and as wide as the part (≥ 8 mm, ~10 px at
    the scan pose); the side face of a tall part seen at an angle is a slope of ``g`` mm per
    pixel whose top layer is a strip ``4 / g`` px wide, and with ``g`` near ``step_split_m / 2``
    (the slope at which the window test stops cutting) it is one or two rows: such a core is
    no part of its own, it is a side split off its part."""
    box = boxes[label - 1]
    assert box is not None
    piece = (labels[box] == label).view(np.uint8)
    top = top_layer(piece, height_m[box])
    return bool(cv2.erode(top, _SQUARE, borderValue=0).any())


def _leans_on_taller(
    labels: NDArray[np.int64],
    label: int,
    height_m: NDArray[np.floating],
    boxes: list[tuple[slice, slice] | None],
) -> bool:
    """Whether piece ``label`` is the side of a taller piece it touches: a slope (its median
    height below ``(1 − _SIDE_DROP)`` of its 95th percentile ``h_top``) of which at least half
    the top layer (:func:`.separate.top_layer`) lies within 2 px of a piece whose top is more
    than 5 mm higher. A side face rises to the top it belongs to, so its highest pixels line
    the border with it; a lower part against a taller one (a gear against a pin, even half
    hidden by it) is flat, its median at its top."""
    box = boxes[label - 1]
    assert box is not None
    ys, xs = box
    y0, x0 = max(ys.start - 3, 0), max(xs.start - 3, 0)
    rows, cols = slice(y0, ys.stop + 3), slice(x0, xs.stop + 3)
    crop = labels[rows, cols]
    piece = (crop == label).view(np.uint8)
    heights = height_m[rows, cols]
    top = top_layer(piece, heights) > 0
    n_top = int(np.count_nonzero(top))
    if n_top == 0:
        return False
    own_h = heights[piece > 0]
    own = _top(own_h)
    if float(np.median(own_h)) > (1.0 - _SIDE_DROP) * own:
        return False  # mostly as high as its top: a top face, not a slope
    ring = cv2.dilate(piece, np.ones((5, 5), np.uint8)) > 0
    taller = np.zeros(crop.shape, dtype=np.uint8)
    for other in np.unique(crop[ring & (piece == 0) & (crop > 0)]):
        other_box = boxes[int(other) - 1]
        assert other_box is not None
        if _top(height_m[other_box][labels[other_box] == other]) > own + 0.005:
            taller[crop == other] = 1
    if not taller.any():
        return False
    near = cv2.dilate(taller, np.ones((5, 5), np.uint8)) > 0
    return int(np.count_nonzero(top & near)) >= 0.5 * n_top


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


@lru_cache(maxsize=4)
def _window(k: int) -> NDArray[np.uint8]:
    """The k x k square window (cached, read-only)."""
    kernel = np.ones((k, k), np.uint8)
    kernel.flags.writeable = False
    return kernel


@lru_cache(maxsize=4)
def _step_limits(depth_scale: float, split_m: float) -> NDArray[np.uint16]:
    """``T[n]``, for every raw value ``n``, the largest raw ``r`` with ``f(r) − f(n) ≤ split_m``
    in float32, ``f(r) = float32(r·depth_scale)`` (the depths :func:`_core` compares). ``f`` is
    monotone, so a window of raw values steps by at most ``split_m`` exactly when its largest
    value is at most ``T[its smallest]`` (cached per scale and step, read-only)."""
    f = np.multiply(np.arange(65536), depth_scale, dtype=np.float64).astype(np.float32)
    s = np.float32(split_m)
    n = np.arange(65536)
    t = np.searchsorted(f, f.astype(np.float64) + float(s), side="right") - 1
    t = np.clip(t, n, 65535)
    for _ in range(8):  # settle the float32 rounding at the edge, one raw value at a time
        t += (t < 65535) & (f[np.minimum(t + 1, 65535)] - f <= s)
        t -= (t > n) & (f[t] - f > s)
    up = f[np.minimum(t + 1, 65535)] - f
    if not (np.all(f[t] - f <= s) and np.all((t == 65535) | (up > s))):
        raise PerceptionError(f"cannot tabulate depth steps of {split_m} m at scale {depth_scale}")
    limits = t.astype(np.uint16)
    limits.flags.writeable = False
    return limits


def _core_of(
    inside: NDArray[np.bool_],
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    k: int,
    split_m: float,
    depth_scale: float,
) -> NDArray[np.bool_]:
    """:func:`_core` of ``D = depth·depth_scale``; on a raw uint16 image without converting it:
    the window's smallest and largest valid raw values (invalid pixels as 65535 and 0) and the
    step test ``largest ≤ T[smallest]`` (:func:`_step_limits`), bit for bit the float test."""
    if depth.dtype != np.uint16:
        return _core(inside, metres(depth, depth_scale), valid, k, split_m)
    kernel = _window(k)
    near = np.asarray(cv2.erode(np.where(valid, depth, np.uint16(65535)), kernel), np.uint16)
    valid_depth = cv2.bitwise_and(depth, depth, mask=valid.view(np.uint8))  # 0 where invalid
    far = np.asarray(cv2.dilate(valid_depth, kernel))
    core = far <= np.take(_step_limits(depth_scale, split_m), near)
    core &= inside
    return core


def _box(contour: NDArray[Any]) -> tuple[int, int, int, int]:
    x, y, w, h = cv2.boundingRect(contour)
    return int(x), int(y), int(w), int(h)


def _any_two_cores(
    mask: NDArray[np.uint8],
    boxes: Sequence[tuple[int, int, int, int]],
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    k: int,
    split_m: float,
    depth_scale: float = 1.0,
) -> bool:
    """Whether the mask inside any of ``boxes`` (``x, y, w, h``, the regions' bounding boxes)
    falls into two or more cores, each computed in its box grown by the window, so exactly as
    on the whole image for the box's own region (other regions reaching into a box can only
    make the answer yes, never no).

    All boxes at once: the grown boxes are laid side by side in a mosaic, ``k`` px apart, with
    nothing valid and no mask between and below them, so a window reaching past its box sees
    only pixels the window's minimum and maximum ignore (as beyond an image edge), and the
    cores are computed and labelled once; a component never spans two boxes (the gaps hold no
    core), so some box holds two exactly when there are more components than boxes with a
    core. Boxes are grouped by height (a group's boxes at least a quarter as tall as its
    tallest), so a mosaic wastes at most three quarters of its area."""
    tiles = []
    for x, y, w, h in boxes:
        rows = slice(max(y - k, 0), min(y + h + k, mask.shape[0]))
        cols = slice(max(x - k, 0), min(x + w + k, mask.shape[1]))
        tiles.append((rows, cols))
    tiles.sort(key=lambda t: t[0].start - t[0].stop)  # tallest first
    group: list[tuple[slice, slice]] = []
    for tile in tiles:
        if group and 4 * (tile[0].stop - tile[0].start) < group[0][0].stop - group[0][0].start:
            if _mosaic_two_cores(group, mask, depth, valid, k, split_m, depth_scale):
                return True
            group = []
        group.append(tile)
    return bool(group) and _mosaic_two_cores(group, mask, depth, valid, k, split_m, depth_scale)


def _mosaic_two_cores(
    tiles: list[tuple[slice, slice]],
    mask: NDArray[np.uint8],
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    k: int,
    split_m: float,
    depth_scale: float,
) -> bool:
    """:func:`_any_two_cores` for the boxes ``tiles`` (row and column slices), in one mosaic."""
    widths = [cols.stop - cols.start for _, cols in tiles]
    starts = [0]
    for w in widths[:-1]:
        starts.append(starts[-1] + w + k)
    shape = (max(rows.stop - rows.start for rows, _ in tiles), starts[-1] + widths[-1])
    d = np.zeros(shape, dtype=depth.dtype)
    v = np.zeros(shape, dtype=np.bool_)
    m = np.zeros(shape, dtype=np.bool_)
    for (rows, cols), x0, w in zip(tiles, starts, widths, strict=True):
        h = rows.stop - rows.start
        d[:h, x0 : x0 + w] = depth[rows, cols]
        v[:h, x0 : x0 + w] = valid[rows, cols]
        np.greater(mask[rows, cols], 0, out=m[:h, x0 : x0 + w])
    core = _core_of(m, d, v, k, split_m, depth_scale)
    n = int(cv2.connectedComponents(core.view(np.uint8), connectivity=8)[0]) - 1
    if n <= 1:
        return False
    # every box holds at most one core exactly when there are no more cores than boxes with any
    occupied = np.add.reduceat(core.any(axis=0), starts) > 0
    return n > int(np.count_nonzero(occupied))


def split_at_steps(
    mask: NDArray[np.uint8],
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    settings: LocalizationSettings,
    focal_px: float,
    marker_min_px: float,
    height_m: NDArray[np.floating],
    depth_scale: float = 1.0,
    outlines: Sequence[NDArray[Any]] | None = None,
) -> NDArray[np.uint8]:
    """``mask`` with a seam cut between parts that meet at a depth step (see module docs);
    ``D = depth·depth_scale`` (metres, or raw units with their scale). ``outlines``, the outer
    contours of ``mask`` (:func:`outer_contours`), are found unless given."""
    if settings.step_split_m <= 0:
        return mask
    if outlines is None:
        outlines = outer_contours(mask)
    boxes = [_box(c) for c in outlines]  # (in the whole image)
    if not boxes:
        return mask
    # the mask's bounding box: every mask pixel lies inside its region's outer contour
    x, y = min(b[0] for b in boxes), min(b[1] for b in boxes)
    w = max(b[0] + b[2] for b in boxes) - x
    h = max(b[1] + b[3] for b in boxes) - y
    k = kernel_px(settings.step_window_px, focal_px, settings)
    # Everything below happens in the mask's bounding box grown by the window: every window
    # around a mask pixel lies inside it, so the result is the one on the whole image.
    rows = slice(max(y - k, 0), min(y + h + k, mask.shape[0]))
    cols = slice(max(x - k, 0), min(x + w + k, mask.shape[1]))
    whole = mask
    mask, depth = mask[rows, cols], depth[rows, cols]
    valid, height_m = valid[rows, cols], height_m[rows, cols]
    own = [(bx - cols.start, by - rows.start, bw, bh) for bx, by, bw, bh in boxes]
    if not _any_two_cores(mask, own, depth, valid, k, settings.step_split_m, depth_scale):
        return whole  # the common case, decided region by region in its own small box
    n_regions, regions = cv2.connectedComponents(mask, connectivity=8)
    core = _core_of(mask > 0, depth, valid, k, settings.step_split_m, depth_scale)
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
        shared = np.bincount(region_of_marker[kept], minlength=n_regions) > 1
        small = [
            m
            for m in kept
            if shared[region_of_marker[m]]
            and (area[m] < marker_min_px or not _has_flat_top(labels, int(m), height_m, boxes)
                 or _leans_on_taller(labels, int(m), height_m, boxes))
            and not _stands_out(labels, int(m), height_m, boxes)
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
