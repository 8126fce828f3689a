"""Touching parts separated by shape: the passes of the distance transform of each region.

Two parts of one height that touch (two pins side by side, a gear against a gear) leave no depth
step between them (:func:`~covillm.perception.steps.split_at_steps` keeps them whole), but their
union has a *neck*, clearest in their top faces (a standing pin's side, seen at an angle,
widens it). For each region ``R`` of the mask (its outer contour filled, so that a gear's bore
or any other hole is no boundary), its top layer ``T = {p ∈ R : h(p) ≥ h_top − max(0.1·h_top,
4 mm)}`` (each piece's holes filled) is taken, and

    d(p)     = Euclidean distance from p ∈ T to the nearest pixel outside T
    peaks    = plateaus of local maxima of d (3x3), d ≥ r_min
    s(a, b)  = the pass between peaks a and b: the highest level t at which a and b lie in one
               connected component of {d ≥ t}

Basins are merged, highest pass first, while ``s(a, b) ≥ shape_neck_ratio · min(peak_a,
peak_b)`` (peaks in separate pieces of ``T`` never meet: they stay apart): the pass of a convex
part (a disc, a rectangle, a pin seen with its chamfer and side) is as high as its smaller peak,
so a single part is never split; two discs that touch meet at a pass far below either radius.
Basins left with less than ``area_min_px`` (scaled) rejoin their neighbour (with no pass to it,
the largest). A pixel of ``R`` goes to the group with the least ``|p − M_m| − r_m`` over its
peaks ``m`` (distance to a peak's pixels less its radius: for touching discs the tangency).
When the top layer holds a single part (a gear against a tall pin whose side, seen at an
angle, slopes down onto the gear: no depth step, and only the pin's top in the layer), the
same is done on the whole filled region ``R``; so it is when the top layer's split leaves a
piece that is not convex (the pixels below the top layer given out in fragments). When neither
finds a neck, a flat top clearly below the top layer splits the region by height
(:func:`plateau_split`: a small gear under the sloping side of a tall pin). The split is
kept only when every piece is convex, as catalog parts are (pixel area over hull area ≥ 0.9): a
toy's leg and body are no two parts; and not when the region is convex once the taller mask
pixels inside its hull are added (:func:`_behind_taller`: a pin leaning over a gear in the
image bites a lobe out of the gear's disc, a concavity that is no neck between two parts).
Between the groups that remain a seam is cut from the mask, so each part keeps its own
outline. The distances are exact and the same on every call (:func:`exact_distance`).
``r_min`` is 1.5 px: smaller peaks are outline noise.

Cost: only regions whose outline is not convex (a convexity defect deeper than 1 px) are looked
at; the distance transform and the level sweep run in each such region's bounding box.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.perception.mask import outer_contours

_R_MIN_PX = 1.5
_TOP_BAND_M = 0.004
_TOP_FRACTION = 0.1
"""The top layer is ``h ≥ h_top − max(_TOP_FRACTION·h_top, _TOP_BAND_M)``: the top faces,
not the sides of standing pins seen at an angle (which join two tops along a wide neck)."""
_SOLIDITY_MIN = 0.9
_WHOLE_SHARE = 0.6
"""A top layer's split that fails the convexity test is tried again on the whole region when
the layer holds at least this share of it (a region mostly of one height: touching gears)."""
_FLAT_M = 0.003
"""A plateau's pixels vary by at most this over 3x3 (m): depth noise, not a slope."""
_FRONT_M = 0.005
"""A part in front of a region stands more than this above the region's top (m)."""
_DEFECT_MIN_PX = 1.0
_LEVELS = 4
"""Levels per pixel of distance in the sweep for the passes."""


def _concave(contour: NDArray[np.int32]) -> bool:
    """Whether the outline has a convexity defect deeper than ``_DEFECT_MIN_PX``."""
    c = contour.reshape(-1, 1, 2)
    if len(c) < 5:
        return False
    hull = cv2.convexHull(c, returnPoints=False)
    if hull is None or len(hull) < 3:
        return False
    try:
        defects = cv2.convexityDefects(c, hull)
    except cv2.error:  # a self-touching outline: look at it
        return True
    if defects is None or len(defects) == 0:
        return False
    return float(np.asarray(defects).reshape(-1, 4)[:, 3].max()) / 256.0 > _DEFECT_MIN_PX


def exact_distance(binary: NDArray[np.uint8]) -> NDArray[np.float32]:
    """Euclidean distance of every pixel to the nearest zero pixel, exact and the same on every
    call. OpenCV's precise transform (:data:`cv2.DIST_MASK_PRECISE`) gives it only up to its
    last bits, and those change from call to call on the same image (6.708204 or 6.7082043 for
    √45): the peaks' plateaus (``d ≥ dilate(d)``) and the ties of :func:`_assign` then change
    with them, and so did the split of some touching pairs. Its square is an integer (``Δu² +
    Δv²`` between pixel centres), so the square is rounded to it and the root taken again."""
    d = np.asarray(cv2.distanceTransform(binary, cv2.DIST_L2, cv2.DIST_MASK_PRECISE))
    # float32 is enough: d² < 2²⁴ is held exactly, and its error (~10⁻⁷ of it) is far below ½
    squared = np.rint(cv2.multiply(d, d))
    return np.asarray(cv2.sqrt(squared), dtype=np.float32)


def _passes(
    dist: NDArray[np.float32], seeds: list[tuple[int, int]]
) -> dict[tuple[int, int], float]:
    """``s(i, j)`` for every pair of peaks (one pixel ``(row, col)`` each): the highest level
    ``t`` (in steps of ``1 / _LEVELS`` px) at which both lie in one 8-connected component of
    ``d ≥ t``."""
    out: dict[tuple[int, int], float] = {}
    rows = np.array([r for r, _ in seeds])
    cols = np.array([c for _, c in seeds])
    n = len(seeds)
    top = float(dist.max())
    for t in np.arange(np.floor(top * _LEVELS) / _LEVELS, 0.0, -1.0 / _LEVELS):
        level = (dist >= t).view(np.uint8)
        comp = cv2.connectedComponents(level, connectivity=8)[1][rows, cols]
        for i in range(n):
            for j in range(i + 1, n):
                if (i, j) not in out and comp[i] == comp[j] and comp[i] > 0:
                    out[(i, j)] = float(t)
        if len(out) == n * (n - 1) // 2:
            break
    return out


def _assign(
    inside: NDArray[np.bool_], markers: NDArray[np.int32], groups: list[list[int]],
    peaks: list[float],
) -> NDArray[np.int32]:
    """Each pixel of ``inside`` to the group ``g`` with the least ``|p − M_m| − r_m`` over its
    peaks ``m`` (``M_m`` the peak's pixels, ``r_m`` its height): the boundary of two touching
    discs falls on their tangency, not half-way between their centres."""
    best = np.full(inside.shape, np.inf, dtype=np.float32)
    out = np.zeros(inside.shape, dtype=np.int32)
    for k, members in enumerate(groups, start=1):
        for m in members:
            free = (markers != m).view(np.uint8)
            d = exact_distance(free) - np.float32(peaks[m])
            closer = d < best
            best[closer] = d[closer]
            out[closer] = k
    out[~inside] = 0
    return out


def basins(
    filled: NDArray[np.uint8],
    ratio: float,
    min_area: float,
    region: NDArray[np.bool_] | None = None,
) -> NDArray[np.int32]:
    """Labels 1..k of the parts in one filled region (0/1 image, see module docs); 1 everywhere
    in the region when it is one part. With ``region`` (a superset of ``filled``: the whole
    region, ``filled`` its top layer) the peaks and passes are taken on ``filled`` and every
    pixel of ``region`` is labelled."""
    inside = filled > 0
    if region is None:
        region = inside
    one = region.astype(np.int32)
    pad = np.pad(filled, 1)
    dist = exact_distance(pad)[1:-1, 1:-1]
    peak = (dist >= cv2.dilate(dist, np.ones((3, 3), np.uint8))) & (dist >= _R_MIN_PX) & inside
    n, found = cv2.connectedComponents(peak.view(np.uint8), connectivity=8)
    markers = np.asarray(found, dtype=np.int32)
    if n <= 2:
        return one
    seeds, peaks = [], []
    for m in range(1, n):
        r, c = np.argwhere(markers == m)[0]
        seeds.append((int(r), int(c)))
        peaks.append(float(dist[r, c]))
    passes = _passes(np.asarray(dist, dtype=np.float32), seeds)
    parent = list(range(n - 1))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    top = list(peaks)
    for (i, j), s in sorted(passes.items(), key=lambda kv: -kv[1]):
        ri, rj = find(i), find(j)
        if ri != rj and s >= ratio * min(top[ri], top[rj]):
            parent[rj] = ri
            top[ri] = max(top[ri], top[rj])
    while True:
        roots = sorted({find(i) for i in range(n - 1)})
        if len(roots) <= 1:
            return one
        groups = [[i + 1 for i in range(n - 1) if find(i) == r] for r in roots]
        lab = _assign(region, markers, groups, [0.0, *peaks])
        areas = np.bincount(lab[region], minlength=len(groups) + 1)[1:]
        k = int(np.argmin(areas))
        if areas[k] >= min_area:
            return lab
        small = roots[k]  # rejoins the group it shares the highest pass with
        links = [(s, find(j) if find(i) == small else find(i))
                 for (i, j), s in passes.items() if small in (find(i), find(j))
                 and find(i) != find(j)]
        if links:
            parent[small] = max(links)[1]
        else:  # a separate top piece too small to be a part: it joins the largest
            parent[small] = roots[int(np.argmax(areas))]


def _all_convex(lab: NDArray[np.int32]) -> bool:
    """Whether every piece is convex as catalog parts are (solidity ``A / A_hull ≥``
    ``_SOLIDITY_MIN``): a split that leaves a crooked piece (a toy's leg and body) is no split
    into parts."""
    for k in range(1, int(lab.max()) + 1):
        piece = (lab == k).astype(np.uint8)
        outline = cv2.findContours(piece, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]
        if len(outline) != 1:
            return False
        hull = float(cv2.contourArea(cv2.convexHull(outline[0])))
        if hull <= 0 or float(np.count_nonzero(piece)) / hull < _SOLIDITY_MIN:
            return False
    return True


def _behind_taller(
    filled: NDArray[np.uint8], mask: NDArray[np.uint8], heights: NDArray[np.floating]
) -> bool:
    """Whether the region's concavity is a taller part standing in front of it: the region
    ``filled`` (0/1) together with the mask pixels of its convex hull that stand more than
    ``_FRONT_M`` above the region's top (within 2 px, across the seam the depth steps cut) is
    convex (solidity ≥ ``_SOLIDITY_MIN``). A gear with a pin leaning over it in the image is
    a disc with a bite, and its two lobes would pass for two parts; two gears that touch have
    the table, not a part, in their neck."""
    inside = filled > 0
    finite = inside & np.isfinite(heights)
    if not finite.any():
        return False
    h_top = float(np.percentile(heights[finite], 95))
    outline = cv2.findContours(filled, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[0]
    hull = np.zeros_like(filled)
    cv2.drawContours(hull, [cv2.convexHull(np.vstack(outline))], -1, 1, cv2.FILLED)
    with np.errstate(invalid="ignore"):
        taller = (mask > 0) & ~inside & (heights > h_top + _FRONT_M)
    if not taller.any():
        return False
    front = cv2.dilate(taller.view(np.uint8), np.ones((5, 5), np.uint8)) > 0
    union = (inside | (front & (hull > 0))).astype(np.uint8)
    pieces = cv2.findContours(union, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]
    if len(pieces) != 1:
        return False
    area = float(cv2.contourArea(cv2.convexHull(pieces[0])))
    solid = np.zeros_like(union)
    cv2.drawContours(solid, pieces, -1, 1, cv2.FILLED)
    return area > 0 and float(np.count_nonzero(solid)) / area >= _SOLIDITY_MIN


def plateau_split(
    filled: NDArray[np.uint8], heights: NDArray[np.floating], step_m: float, min_area: float
) -> NDArray[np.int32]:
    """Labels 1 (the tall part) and 2 (a lower one) when the region ``filled`` holds, besides
    its top layer, a flat top clearly below it; 1 everywhere in the region otherwise.

    A small gear against a tall pin seen at an angle: the pin's side slopes down onto the
    gear's top, so there is no depth step between them, and the union of the gear's disc and
    the side's strip has no neck (the strip is no wider where it meets the disc). But the
    gear's top is a plateau: ``P`` = the flat pixels (3x3 range ≤ ``_FLAT_M``) more than
    ``step_m`` below the top layer; its level ``L`` is their median and the plateau is the
    region's pixels within ``band(L) = max(0.1·L, 4 mm)`` of it, at least ``min_area``
    pixels in one piece. Pixels above ``L + band(L)`` are the tall part (its top and its
    sides), the rest the lower part. A single part has one top (a gear's bore shows the
    table, below ``h_m``; a pin's side is a slope, not flat)."""
    one = (filled > 0).astype(np.int32)
    inside = (filled > 0) & np.isfinite(heights)
    if np.count_nonzero(inside) < 2 * min_area:
        return one
    h = np.where(inside, heights, np.nan).astype(np.float32)
    h_top = float(np.percentile(h[inside], 95))
    lower = inside & (h < h_top - max(_TOP_FRACTION * h_top, _TOP_BAND_M) - step_m)
    if np.count_nonzero(lower) < min_area:
        return one
    square = np.ones((3, 3), np.uint8)
    hi = cv2.dilate(np.where(inside, h, -np.inf).astype(np.float32), square)
    lo = cv2.erode(np.where(inside, h, np.inf).astype(np.float32), square)
    with np.errstate(over="ignore", invalid="ignore"):  # ±inf outside the region
        flat = lower & (hi - lo <= _FLAT_M)
    if np.count_nonzero(flat) < min_area / 2:
        return one
    level = float(np.median(h[flat]))
    band = max(_TOP_FRACTION * level, _TOP_BAND_M)
    plateau = (inside & (np.abs(h - level) <= band)).view(np.uint8)
    n, _, stats, _ = cv2.connectedComponentsWithStats(plateau, connectivity=8)
    if n < 2 or stats[1:, cv2.CC_STAT_AREA].max() < min_area:
        return one
    with np.errstate(invalid="ignore"):
        tall = (filled > 0) & (heights > level + band)
    lab = np.where(filled > 0, np.where(tall, 1, 2), 0).astype(np.int32)
    for k in (1, 2):  # each part one piece: stray bits (a slope's foot) go to the other one
        n, comp, stats, _ = cv2.connectedComponentsWithStats((lab == k).view(np.uint8) * 1,
                                                             connectivity=8)
        if n > 2:
            keep = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
            lab[(comp > 0) & (comp != keep)] = 3 - k
    return lab


def top_layer(
    filled: NDArray[np.uint8], heights: NDArray[np.floating]
) -> NDArray[np.uint8]:
    """The region's top layer, ``h ≥ h_top − max(0.1·h_top, 4 mm)`` (``h_top``: its 95th
    percentile height), each piece's holes filled (0/1)."""
    inside = (filled > 0) & np.isfinite(heights)
    if not inside.any():
        return filled
    h_top = float(np.percentile(heights[inside], 95))
    top = (inside & (heights >= h_top - max(_TOP_FRACTION * h_top, _TOP_BAND_M))).astype(np.uint8)
    pieces = cv2.findContours(top, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]
    out = np.zeros_like(top)
    cv2.drawContours(out, pieces, -1, 1, cv2.FILLED)
    return out


def separate_touching(
    mask: NDArray[np.uint8],
    height_m: NDArray[np.floating],
    settings: LocalizationSettings,
    area_scale: float,
    outlines: Sequence[NDArray[np.int32]] | None = None,
) -> tuple[NDArray[np.uint8], Sequence[NDArray[np.int32]] | None]:
    """``mask`` with a seam cut between touching parts of each region (see module docs), and
    its outer contours (``outlines`` unchanged, or ``None`` to be found again, when cut)."""
    if not settings.shape_split:
        return mask, outlines
    contours = outer_contours(mask) if outlines is None else outlines
    a_min = settings.area_min_px * area_scale
    plateau_min = settings.split_min_px * area_scale
    step_min = max(settings.step_split_m, _TOP_BAND_M)
    out: NDArray[np.uint8] | None = None
    for c in contours:
        if cv2.contourArea(c) < 2 * a_min or not _concave(c):
            continue
        x, y, w, h = cv2.boundingRect(c)
        filled = np.zeros((h, w), dtype=np.uint8)
        cv2.drawContours(filled, [c.reshape(-1, 1, 2)], -1, 1, cv2.FILLED, offset=(-x, -y))
        top = top_layer(filled, height_m[y : y + h, x : x + w])
        lab = basins(top, settings.shape_neck_ratio, a_min, filled > 0)
        # one top (a lower part against a taller one, or no two parts), or a split of the top
        # layer, most of the region, that leaves a piece that is no part (the few pixels below
        # the top layer given out in fragments): the whole region is tried
        if lab.max() <= 1 or (
            not _all_convex(lab)
            and np.count_nonzero(top) >= _WHOLE_SHARE * np.count_nonzero(filled)
        ):
            lab = basins(filled, settings.shape_neck_ratio, a_min)
        if lab.max() <= 1:
            lab = plateau_split(filled, height_m[y : y + h, x : x + w], step_min, plateau_min)
        if lab.max() <= 1 or not _all_convex(lab):
            continue
        if _behind_taller(filled, mask[y : y + h, x : x + w], height_m[y : y + h, x : x + w]):
            continue
        ring = np.ones((3, 3), np.uint8)
        hi = cv2.dilate(lab.astype(np.float32), ring)
        lo = cv2.erode(np.where(lab > 0, lab, np.inf).astype(np.float32), ring)
        seam = (lab > 0) & ((hi != lab) | (lo != lab))
        if out is None:
            out = mask.copy()
        out[y : y + h, x : x + w][seam] = 0
    if out is None:
        return mask, outlines
    return out, None
