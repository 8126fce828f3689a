"""Raised supports: platforms, fixture plates and kitting trays the parts lie on.

A support is a region standing above the table (or the paper's constant surface) whose top is a
plane and which is far larger than any catalog part. It is found among the regions of the binary
mask ``M_b`` (:func:`find_supports`):

1. *Candidates*: outer contours of ``M_b`` whose filled footprint ``F`` covers at least
   ``support_min_area_m2`` on the support's own depth, ``A_px · (z / f_x)(z / f_y)`` with ``z``
   the median depth on every ``_RING_STEP``-th outline point.
2. *Plane*: the valid pixels of ``F`` on a regular grid (about ``_SAMPLE`` of them) are
   deprojected, ``P = (x_n·D, y_n·D, D)``, and a plane ``n·P + c = 0`` (unit ``n`` toward the
   camera, ``c > 0``) is found by the table fit's RANSAC and least squares
   (:func:`~covillm.perception.ransac.fit_plane`, inliers ``|n·P + c| < support_inlier_m``).
   It is a support when its normal is within ``support_max_tilt`` of the table's (the optical
   axis for the mode surface) and its top covers ``support_min_area_m2``: every inlier pixel
   of ``F`` (not only the grid's), the holes of the inlier pixels filled (parts standing on
   the top hide it but lie inside its outline: five parts can hide a quarter of a platform),
   times ``mean(z²) / (f_x f_y)`` over the sample's inliers.
   A tray's floor, even when lower than ``h_m`` and so outside ``M_b``, lies inside the walls'
   footprint and is found the same way.
3. *Heights*: inside ``F`` a pixel's height becomes its height above the support plane,
   ``h_s = n·P + c``, where ``h_s ≥ −support_inlier_m``; below the plane (a part beside the
   platform that touches it, the platform's own side faces) the table height stays.
4. *Rims*: inside ``F`` the mask is recomputed from the new heights (and opened). A piece of it
   that reaches ``F``'s outline and has most of its pixels within ``_RIM_M`` of that outline is a
   rim (a tray's walls, a platform's side faces seen at an angle): its pixels within ``_RIM_M``
   of the outline are removed and the mask opened again, so a part standing next to a wall
   keeps its core while the support is never a detection. A piece standing on the support
   (most pixels above its plane) that meets the outline along less than ``_RIM_CONTACT_M``
   (the long side of the minimum-area rectangle of the outline pixels it covers) is no rim but
   a part at the edge: a tall pin's top overhangs the outline in the image. Walls and side
   faces run along the outline (≥ 0.15 m on the twin's dev seeds; edge pins ≤ 0.015 m).

The supports go to ``detections.json`` as the optional ``supports`` list, and each part's height
is measured from the support under it.

Cost: the box of ``F`` is touched by a few whole-box passes (the plane's heights on the raw
image, the new mask and its opening, a 3x3 erosion for the band along the outline); the distance
transform and the labelling of step 4 run only when the new mask reaches that band, and the
outer contours are found again only inside ``F``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal, cast

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.mask import ellipse, kernel_px, metres, outer_contours
from covillm.perception.planes import Plane, ray_axes
from covillm.perception.ransac import fit_plane
from covillm.perception.surface import Surface

_SAMPLE = 600
"""About this many footprint pixels are used to fit a support's plane."""
_ITERATIONS = 60
"""RANSAC triples per candidate (the table fit's fixed draws, :func:`ransac.fit_plane`)."""
_SQUARE = np.ones((3, 3), np.uint8)
_RING_STEP = 4
"""Every 4th outline point gives a candidate's depth (its median)."""
_RIM_M = 0.015
"""Width of the band along a support's outline in which wall and side pieces lie (m)."""
_RIM_SHARE = 0.5
"""A piece with more than this share of its pixels in the band is a rim."""
_RIM_CONTACT_M = 0.03
"""A piece standing on the support that meets its outline along less than this is a part seen
at the edge (a tall pin's top overhangs the outline in the image), not a wall (m)."""


@dataclass(frozen=True)
class Support:
    """One raised support: its plane in the camera frame and where it lies in the image."""

    id: int
    kind: Literal["platform", "tray"]
    normal: tuple[float, float, float]
    offset: float
    """``normal · P + offset = 0`` (m, camera frame); ``normal`` toward the camera."""
    height_m: float
    """Median height of its top above the table (m)."""
    tilt_rad: float
    """Angle between its normal and the table's."""
    area_m2: float
    """Area of its flat top (its inliers, what stands on them included), on its own depth
    (m²)."""
    pixel: tuple[float, float]
    bbox_px: tuple[int, int, int, int]
    """``x, y, w, h`` of the footprint."""
    contour: NDArray[np.int32]
    """Outline of the footprint, (N, 2)."""


@dataclass
class SupportResult:
    """The supports, the mask with them removed, and the heights measured from them."""

    supports: list[Support]
    mask: NDArray[np.uint8]
    outlines: Sequence[NDArray[np.int32]]
    support_of: NDArray[np.uint8] | None
    """Per pixel, the id of the support its height is measured from (0: the table)."""

    def support_at(self, pixel: tuple[float, float]) -> int | None:
        if self.support_of is None:
            return None
        h, w = self.support_of.shape
        u = min(max(round(pixel[0]), 0), w - 1)
        v = min(max(round(pixel[1]), 0), h - 1)
        k = int(self.support_of[v, u])
        return k or None


def _table_normal(surface: Surface) -> NDArray[np.float64]:
    if surface.kind == "plane" and surface.planes:
        return np.asarray(surface.planes[0].normal, dtype=np.float64)
    return np.array([0.0, 0.0, -1.0])


def find_supports(
    mask: NDArray[np.uint8],
    outlines: Sequence[NDArray[np.int32]],
    depth: NDArray[Any],
    valid: NDArray[np.bool_],
    height_m: NDArray[np.floating],
    intrinsics: Intrinsics,
    surface: Surface,
    settings: LocalizationSettings,
    depth_scale: float = 1.0,
    in_place: bool = False,
) -> SupportResult:
    """The supports among the regions of ``mask`` (see module docs). ``height_m`` is changed in
    place inside each support's footprint; the returned mask and outlines are ``mask`` and
    ``outlines`` themselves when there is no support. ``in_place``: the new mask is written
    into ``mask`` itself (no copy; for a caller that keeps only the returned one)."""
    none = SupportResult([], mask, outlines, None)
    if not settings.supports:
        return none
    fx, fy = intrinsics.fx, intrinsics.fy
    width = mask.shape[1]
    depth_flat, valid_flat = depth.reshape(-1), valid.reshape(-1)
    candidates = []
    for c in outlines:
        area_px = float(cv2.contourArea(c))
        if area_px * (settings.d_max / fx) * (settings.d_max / fy) < settings.support_min_area_m2:
            continue  # cannot be large enough even at the farthest depth
        ring = c.reshape(-1, 2)[::_RING_STEP]
        at = ring[:, 1] * width + ring[:, 0]  # flat indices: one gather each
        d = depth_flat.take(at).compress(valid_flat.take(at))
        if d.size == 0:
            continue
        z = _median(d) * depth_scale
        if area_px * (z / fx) * (z / fy) >= settings.support_min_area_m2:
            candidates.append((c, z))
    if not candidates:
        return none

    xn_axis, yn_axis = ray_axes(intrinsics)
    table_n = _table_normal(surface)
    tol = settings.support_inlier_m
    out = mask if in_place else mask.copy()
    support_of = np.zeros((mask.shape[0], mask.shape[1]), dtype=np.uint8)
    supports: list[Support] = []
    feet: list[tuple[NDArray[np.uint8], int, int]] = []
    focal = float(np.sqrt(fx * fy))
    k_open = kernel_px(settings.morph_open_px, focal, settings) if settings.morph_open_px else 0
    for c, z_outline in candidates:
        x, y, w, h = cv2.boundingRect(c)
        foot = np.zeros((h, w), dtype=np.uint8)
        cv2.drawContours(foot, [c.reshape(-1, 1, 2)], -1, 1, cv2.FILLED, offset=(-x, -y))
        inside = foot.view(np.bool_) & valid[y : y + h, x : x + w]
        n_in = int(np.count_nonzero(inside))
        if n_in < 3:
            continue
        # the plane from the footprint's valid pixels on a grid of every step-th row and column
        step = max(1, int(np.sqrt(n_in / _SAMPLE)))
        grid = np.s_[y : y + h : step, x : x + w : step]
        sub = inside[::step, ::step]
        on_grid = np.flatnonzero(sub)
        z_sel = metres(depth[grid].take(on_grid), depth_scale)
        xg, yg = _axes_at(_axes(xn_axis, yn_axis, grid), on_grid, sub.shape)
        pts = np.empty((3, len(z_sel)))  # (3, N), float64
        np.multiply(xg, z_sel, out=pts[0])
        np.multiply(yg, z_sel, out=pts[1])
        pts[2] = z_sel
        fit = fit_plane(pts, tol, _ITERATIONS)
        if fit is None:
            continue
        normal, offset = fit
        tilt = float(np.arccos(min(1.0, abs(float(normal @ table_n)))))
        if tilt > settings.support_max_tilt:
            continue
        inl = np.abs(normal @ pts + offset) < tol
        if not inl.any():
            continue
        flat = height_m[grid].take(on_grid[inl])  # the table height of its top's sample points
        top = _median(flat)
        plane = Plane((float(normal[0]), float(normal[1]), float(normal[2])), offset, 0.0)
        box = np.s_[y : y + h, x : x + w]
        h_s = _plane_height(plane, depth[box], _axes(xn_axis, yn_axis, box), depth_scale)
        h_s = h_s.astype(height_m.dtype, copy=False)
        # its top: the inlier pixels of the footprint with what stands on them (their holes
        # filled), each of about (z/f)² m² (the mean z² of the sample's inliers); counted on all
        # pixels, not on the sample grid, whose phase alone moves the count by several per cent
        n_top = _filled_px(inside & (np.abs(h_s) < tol))
        z_in = z_sel.compress(inl)
        area_m2 = n_top * float(np.dot(z_in, z_in) / len(z_in)) / (fx * fy)
        if area_m2 < settings.support_min_area_m2:
            continue
        on = inside & (h_s >= -tol)
        np.copyto(height_m[box], h_s, where=on)
        sid = len(supports) + 1
        np.copyto(support_of[box], sid, where=on)
        box_h = height_m[box]
        rim_px = max(2, round(_RIM_M * focal / z_outline))
        kind = _clear_rims(out, foot, on, box_h, valid, (x, y, w, h), settings, rim_px, k_open)
        m = cv2.moments(c)  # of the outline polygon (Green's theorem), not of its pixels
        pixel = (m["m10"] / m["m00"], m["m01"] / m["m00"]) if m["m00"] else (x + w / 2, y + h / 2)
        feet.append((foot, x, y))
        supports.append(
            Support(
                id=sid,
                kind=kind,
                normal=plane.normal,
                offset=float(offset),
                height_m=top,
                tilt_rad=tilt,
                area_m2=area_m2,
                pixel=(float(pixel[0]), float(pixel[1])),
                bbox_px=(int(x), int(y), int(w), int(h)),
                contour=c.reshape(-1, 2).astype(np.int32),
            )
        )
    if not supports:
        return none
    return SupportResult(supports, out, _outlines_after(out, outlines, feet), support_of)


def _plane_height(
    plane: Plane,
    depth: NDArray[Any],
    axes: tuple[NDArray[np.float32], NDArray[np.float32]],
    depth_scale: float,
) -> NDArray[np.float32]:
    """``D·(a·x_n + b·y_n + c) + offset`` (float32) on a box, ``x_n``, ``y_n`` a row and a
    column (or grids) of it: :meth:`Plane.height_m` for a plane without a bowl, in three
    passes over the box (the factor, its product with the raw depth, the offset)."""
    a, b, c = (np.float32(v * depth_scale) for v in plane.normal)
    xg, yg = axes
    factor = b * yg + (a * xg + c)  # (h, w) by broadcasting
    h = np.multiply(factor, depth, dtype=np.float32)
    h += np.float32(plane.offset)
    return h


def _filled_px(top: NDArray[np.bool_]) -> int:
    """Pixels of ``top`` with every hole filled: a part standing on a support hides its top
    but lies inside the top's outline, so the top is as large as the support however many
    parts stand on it."""
    pieces = cv2.findContours(top.view(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[0]
    filled = np.zeros(top.shape, dtype=np.uint8)
    cv2.drawContours(filled, pieces, -1, 1, cv2.FILLED)
    return int(cv2.countNonZero(filled))


def _median(values: NDArray[Any]) -> float:
    """The upper median (one partition, no mean of the middle two)."""
    k = len(values) // 2
    return float(np.partition(values, k)[k])


def _axes(
    xn: NDArray[np.float32], yn: NDArray[np.float32], box: tuple[slice, slice]
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """``x_n``, ``y_n`` of :func:`ray_axes` on the pixels ``box`` (rows, columns): a row and a
    column when they are separable, else the grids' crops."""
    rows, cols = box
    if xn.shape[0] == 1 and yn.shape[1] == 1:
        return xn[:, cols], yn[rows, :]
    return xn[rows, cols], yn[rows, cols]


def _axes_at(
    axes: tuple[NDArray[np.float32], NDArray[np.float32]],
    flat: NDArray[np.intp],
    shape: tuple[int, int],
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """``x_n``, ``y_n`` (:func:`_axes` of a box of ``shape``) at the box's flat pixel indices
    ``flat``: from the row and the column by the indices' column and row when separable."""
    xg, yg = axes
    if xg.shape[0] == 1 and yg.shape[1] == 1:
        rows, cols = np.divmod(flat, shape[1])
        return xg[0].take(cols), yg[:, 0].take(rows)
    return xg.reshape(-1).take(flat), yg.reshape(-1).take(flat)


def _outlines_after(
    out: NDArray[np.uint8],
    outlines: Sequence[NDArray[np.int32]],
    feet: list[tuple[NDArray[np.uint8], int, int]],
) -> Sequence[NDArray[np.int32]]:
    """The outer contours of ``out``, which changed only inside the footprints ``feet``: the
    old outlines outside them, and the new ones found in each footprint's box alone. (Two
    supports: all found again, as their boxes may overlap.)"""
    if len(feet) != 1:
        return outer_contours(out)
    foot, x, y = feet[0]
    h, w = foot.shape
    kept = []
    for c in outlines:
        u, v = int(c[0, 0, 0]) - x, int(c[0, 0, 1]) - y
        if not (0 <= u < w and 0 <= v < h and foot[v, u]):
            kept.append(c)  # another region: a footprint holds all of a region or none of it
    box = out[y : y + h, x : x + w]
    inner = cv2.bitwise_and(box, box, mask=foot)
    found = cv2.findContours(inner, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE, offset=(x, y))[0]
    return [*kept, *cast(Sequence[NDArray[np.int32]], found)]


def _contact_px(touch: NDArray[np.bool_]) -> float:
    """Length of a piece's contact with the outline: the long side of the minimum-area
    rectangle around the outline pixels it covers (px)."""
    ys, xs = np.nonzero(touch)
    if len(xs) < 2:
        return float(len(xs))
    rect = cv2.minAreaRect(np.column_stack((xs, ys)).astype(np.float32))
    return float(max(rect[1]))


def _clear_rims(
    out: NDArray[np.uint8],
    foot: NDArray[np.uint8],
    on: NDArray[np.bool_],
    box_h: NDArray[np.floating],
    valid: NDArray[np.bool_],
    box: tuple[int, int, int, int],
    settings: LocalizationSettings,
    rim_px: int,
    k_open: int,
) -> Literal["platform", "tray"]:
    """Recompute ``out`` inside the footprint ``foot`` from the new heights ``box_h`` and drop
    the rim pieces (those reaching the outline with most pixels within ``rim_px`` of it);
    ``"tray"`` when a rim piece stood on the support (``on``: walls), not beside it. When no
    pixel of the new mask lies in the band along the outline, there is no rim and the distance
    transform and the labelling are skipped."""
    x, y, w, h = box
    inside = foot.view(np.bool_)
    # 255 where a valid footprint pixel stands above h_m (cv2: one pass each, uint8 masks)
    keep = cv2.bitwise_and(foot, valid[y : y + h, x : x + w].view(np.uint8))
    above = cv2.compare(box_h, settings.h_m, cv2.CMP_GT)  # type: ignore[call-overload]
    new = np.asarray(cv2.bitwise_and(above, above, mask=keep), dtype=np.uint8)
    kernel = ellipse(max(k_open, 1))
    if k_open > 1:
        new = np.asarray(cv2.morphologyEx(new, cv2.MORPH_OPEN, kernel), dtype=np.uint8)
    region = out[y : y + h, x : x + w]
    # the band: footprint pixels with an 8-neighbour outside it (exactly d ≤ 1.5 of the 3x3 L2
    # distance transform: 0.955 beside, 1.369 diagonal to an outside pixel); beyond the box
    # is outside (a zero border)
    eroded = cv2.erode(foot, _SQUARE, borderType=cv2.BORDER_CONSTANT, borderValue=0)
    band_u8 = cv2.compare(foot, eroded, cv2.CMP_GT)
    if not cv2.countNonZero(cv2.bitwise_and(new, band_u8)):  # nothing reaches the outline
        np.copyto(region, new, where=inside)
        return "platform"
    edge = np.zeros((h + 2, w + 2), dtype=np.uint8)
    edge[1:-1, 1:-1] = foot
    band = band_u8 > 0
    near = cv2.distanceTransform(edge, cv2.DIST_L2, 3)[1:-1, 1:-1] <= rim_px
    contact_px = rim_px * _RIM_CONTACT_M / _RIM_M
    n, labels, stats, _ = cv2.connectedComponentsWithStats(new, connectivity=8)
    walls = False
    cut = False
    for k in range(1, n):
        piece = labels == k
        if not np.any(piece & band):
            continue
        area = stats[k, cv2.CC_STAT_AREA]
        if np.count_nonzero(piece & near) <= _RIM_SHARE * area:
            continue
        standing = np.count_nonzero(piece & on) > 0.5 * area
        if standing and _contact_px(piece & band) < contact_px:
            continue  # a part at the edge: walls and side faces run along the outline
        new[piece & near] = 0  # the rim goes; a part standing next to it keeps its core
        cut = True
        walls = walls or standing
    if cut and k_open > 1:
        new = np.asarray(cv2.morphologyEx(new, cv2.MORPH_OPEN, kernel), dtype=np.uint8)
    np.copyto(region, new, where=inside)
    return "tray" if walls else "platform"
