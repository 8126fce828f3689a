"""The operator's picture: colourised depth, part outlines, large ids and a legend line.

The depth is shown measured from the fitted surface (the height map, normalized from the surface
to the tallest part) and coloured with :data:`cv2.COLORMAP_TURBO`, surface = blue, tall = red; a
tilted table is then one colour and the parts stand out. Invalid pixels are black and everything
outside the parts is dimmed. Each part gets its outline, a dot at its centroid and its id
in a round badge beside it, sized with the image (readable at a glance on a laptop screen).
Supports (platforms, trays: never parts) are tinted and outlined in :data:`SUPPORT_BGR`
(magenta) with their own "S1" tags; a part's suggestion from the memory of components, if any,
is written beside its badge ("small gear 0.97?": a guess until the operator confirms it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.perception.errors import PerceptionError

if TYPE_CHECKING:
    from covillm.perception.localize import Localization

_FONT = cv2.FONT_HERSHEY_DUPLEX
_WHITE = (255, 255, 255)
_BLACK = (0, 0, 0)
_BADGE = (40, 40, 40)
SUPPORT_BGR = (200, 40, 220)
"""Colour of the supports on the overlay (magenta: no height colour is magenta)."""


def colorize_height(height_m: NDArray[np.floating], top_m: float) -> NDArray[np.uint8]:
    """BGR image of the depth measured from the surface: TURBO from the surface (blue) to
    ``top_m`` above it (red); invalid (NaN) pixels black."""
    valid = np.isfinite(height_m)
    x = np.clip(np.nan_to_num(height_m, nan=0.0) / max(top_m, 1e-3), 0.0, 1.0)
    out = np.asarray(cv2.applyColorMap((x * 255).astype(np.uint8), cv2.COLORMAP_TURBO))
    out[~valid] = 0
    return out.astype(np.uint8)


@dataclass(frozen=True)
class Badge:
    """An id label on the overlay: a disc of ``radius`` px at ``centre``, led to ``anchor`` (the
    part's centroid), all in overlay pixels."""

    id: int
    anchor: tuple[int, int]
    centre: tuple[int, int]
    radius: int


def place_badges(
    parts: NDArray[np.bool_],
    anchors: list[tuple[int, int]],
    radius: int,
    gap: int,
    top: int = 0,
) -> list[tuple[int, int]]:
    """Centres for one badge per anchor such that no badge covers a part pixel or another badge.

    Greedy, in the given order: the free space is the image minus the parts, the banner (rows
    ``< top``), a one-pixel border and the badges placed so far (each a disc of ``radius + gap``).
    With ``dt`` the Euclidean distance transform of the free space (distance to the nearest blocked
    pixel), a disc of radius ``r`` at ``p`` covers no blocked pixel iff ``dt(p) > r``; a badge
    goes to the pixel nearest its anchor among those with ``dt > radius + gap``, so two badges'
    centres end at least ``2 radius + gap`` apart and every badge keeps ``gap`` from every part.
    Where no such pixel is left, the freest pixel (largest ``dt``) is taken.
    """
    h, w = parts.shape
    blocked = np.asarray(parts, np.uint8).copy()
    blocked[: max(top, 1)] = 1
    blocked[-1:] = 1
    blocked[:, :1] = 1
    blocked[:, -1:] = 1
    yy, xx = np.mgrid[0:h, 0:w]
    out: list[tuple[int, int]] = []
    for u, v in anchors:
        free = np.asarray(blocked == 0, np.uint8)
        dt = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        ok = dt > radius + gap
        if ok.any():
            d2 = np.where(ok, (xx - u) ** 2 + (yy - v) ** 2, np.iinfo(np.int64).max)
            cy, cx = np.unravel_index(int(np.argmin(d2)), d2.shape)
        else:
            cy, cx = np.unravel_index(int(np.argmax(dt)), dt.shape)
        centre = (int(cx), int(cy))
        out.append(centre)
        cv2.circle(blocked, centre, radius + gap, 1, -1)
    return out


def _text(img: NDArray[np.uint8], text: str, org: tuple[int, int], scale: float, w: int) -> None:
    cv2.putText(img, text, org, _FONT, scale, _BLACK, w + 3, cv2.LINE_AA)
    cv2.putText(img, text, org, _FONT, scale, _WHITE, w, cv2.LINE_AA)


def legend(loc: Localization) -> str:
    """One line: surface depth, surface model, number of parts."""
    surface = loc.surface
    if surface.kind == "plane":
        tilt = np.degrees(surface.planes[0].tilt_rad)
        model = f"table plane tilted {tilt:.1f} deg"
        walls = len(surface.planes) - 1
        if walls:
            model += f" + {walls} wall{'s' if walls > 1 else ''}"
    else:
        model = "constant surface (histogram mode)"
    n = len(loc.detections)
    text = f"d_s {loc.surface_depth_m * 1000:.0f} mm | {model} | {n} part{'s' if n != 1 else ''}"
    if loc.supports:
        m = len(loc.supports)
        text += f" | {m} support{'s' if m != 1 else ''}"
    return text


@dataclass(frozen=True)
class _Layout:
    k: int  # whole enlargement factor of the frame
    unit: float  # drawing unit (1 at 480 rows)
    parts: NDArray[np.bool_]  # part pixels at the overlay's size
    badges: list[Badge]

    @property
    def line(self) -> int:
        return max(1, round(2 * self.unit))

    @property
    def banner(self) -> int:
        return round(30 * self.unit)


def _layout(loc: Localization, min_width: int) -> _Layout:
    height = loc.height_m
    k = max(1, -(-min_width // height.shape[1]))
    parts = np.zeros(height.shape, dtype=np.uint8)
    for det in loc.detections:
        cv2.drawContours(parts, [det.contour.reshape(-1, 1, 2)], -1, 1, thickness=cv2.FILLED)
    big = np.asarray(cv2.resize(parts, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST))
    unit = max(big.shape[0] / 480.0, 1.0) * (0.75 if k > 1 else 1.0)
    line = max(1, round(2 * unit))
    radius = round(17 * unit)
    anchors = [
        (round((d.pixel[0] + 0.5) * k - 0.5), round((d.pixel[1] + 0.5) * k - 0.5))
        for d in loc.detections
    ]
    # the outline drawn around each part is ``line + 2`` px wide: keep the badges off it too
    centres = place_badges(big > 0, anchors, radius, gap=line + 3, top=round(30 * unit))
    badges = [
        Badge(d.id, a, c, radius)
        for d, a, c in zip(loc.detections, anchors, centres, strict=True)
    ]
    return _Layout(k, unit, big > 0, badges)


def badge_layout(loc: Localization, min_width: int = 1280) -> list[Badge]:
    """Where :func:`render_overlay` draws each id badge (overlay pixels), without drawing."""
    return _layout(loc, min_width).badges


def render_overlay(loc: Localization, min_width: int = 1280,
                   colour: NDArray[np.uint8] | None = None,
                   suggestions: dict[int, str] | None = None) -> NDArray[np.uint8]:
    """The overlay as a BGR ``uint8`` image, the frame enlarged by a whole factor to at least
    ``min_width`` pixels wide (a 640x480 frame becomes 1280x960, so small parts stay visible).
    Drawn on ``colour`` (RGB aligned to the depth image) when given, else on the height map;
    ``suggestions``: detection id → the memory's guess, written beside its badge.
    Id badges sit on the table beside their parts (see :func:`place_badges`), never on a part
    or on each other, each joined to its part's centroid by a leader line."""
    lay = _layout(loc, min_width)
    k, unit, line = lay.k, lay.unit, lay.line
    tops = [d.height_m for d in loc.detections]
    if colour is not None and colour.shape[:2] == loc.height_m.shape:
        img = np.ascontiguousarray(colour[:, :, ::-1])
    else:
        img = colorize_height(loc.height_m, max([0.03, *tops]))
    img = np.asarray(cv2.resize(img, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST), np.uint8)
    dim = ~lay.parts
    img[dim] = (img[dim] * 0.55).astype(np.uint8)
    for sup in loc.supports:
        tint = np.zeros(img.shape[:2], dtype=np.uint8)
        c = sup.contour.reshape(-1, 1, 2) * k + k // 2
        cv2.drawContours(tint, [c], -1, 1, thickness=cv2.FILLED)
        on = (tint > 0) & dim
        img[on] = (0.6 * img[on] + 0.4 * np.array(SUPPORT_BGR)).astype(np.uint8)

    for det in loc.detections:
        c = det.contour.reshape(-1, 1, 2) * k + k // 2
        cv2.drawContours(img, [c], -1, _BLACK, line + 2, cv2.LINE_AA)
        cv2.drawContours(img, [c], -1, _WHITE, line, cv2.LINE_AA)
    for sup in loc.supports:
        c = sup.contour.reshape(-1, 1, 2) * k + k // 2
        cv2.drawContours(img, [c], -1, SUPPORT_BGR, line + 1, cv2.LINE_AA)
        x, y, _, _ = sup.bbox_px
        org = (round((x + 4) * k), round((y + 4) * k + 24 * unit))
        _text(img, f"S{sup.id} {sup.kind} {sup.height_m * 1000:.0f} mm", org, 0.6 * unit, 1)
    scale, thick = 0.95 * unit, max(1, round(2 * unit))
    for b in lay.badges:  # leader lines first, so no line crosses a badge
        cv2.line(img, b.anchor, b.centre, _BLACK, line + 2, cv2.LINE_AA)
        cv2.line(img, b.anchor, b.centre, _WHITE, line, cv2.LINE_AA)
        cv2.circle(img, b.anchor, max(2, round(4 * unit)), _BLACK, -1, cv2.LINE_AA)
        cv2.circle(img, b.anchor, max(1, round(3 * unit)), _WHITE, -1, cv2.LINE_AA)
    for b in lay.badges:
        cv2.circle(img, b.centre, b.radius, _BADGE, -1, cv2.LINE_AA)
        cv2.circle(img, b.centre, b.radius, _WHITE, line, cv2.LINE_AA)
        label = str(b.id)
        s = scale if len(label) < 2 else 0.75 * scale
        (tw, th), _ = cv2.getTextSize(label, _FONT, s, thick)
        org = (b.centre[0] - tw // 2, b.centre[1] + th // 2)
        cv2.putText(img, label, org, _FONT, s, _WHITE, thick, cv2.LINE_AA)
        guess = (suggestions or {}).get(b.id)
        if guess:
            _text(img, f"{guess}?", (b.centre[0] + b.radius + 4, org[1]), 0.5 * unit, 1)

    banner = lay.banner
    img[:banner] = (img[:banner] * 0.3).astype(np.uint8)
    _text(img, legend(loc), (round(8 * unit), round(21 * unit)), 0.6 * unit, max(1, round(unit)))
    return img


def write_overlay(loc: Localization, path: str | Path,
                  colour: NDArray[np.uint8] | None = None,
                  suggestions: dict[int, str] | None = None) -> Path:
    """Render :func:`render_overlay` to a PNG file."""
    path = Path(path)
    img = render_overlay(loc, colour=colour, suggestions=suggestions)
    if not cv2.imwrite(str(path), img, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise PerceptionError(f"cannot write overlay image {path}")
    return path
