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


def _badge_centre(
    pixel: tuple[float, float], radius: int, taken: list[tuple[int, int]], size: tuple[int, int]
) -> tuple[int, int]:
    """A free spot for an id badge beside ``pixel``: the first of eight directions at three
    distances that overlaps no earlier badge, kept inside the image (below the legend banner)."""
    h_img, w_img = size
    u, v = pixel
    top = 3 * radius
    best = None
    for reach in (1.9, 3.0, 4.2):
        for ang in (-45, -135, 45, 135, 0, 180, -90, 90):
            a = np.radians(ang)
            cx = int(np.clip(u + reach * radius * np.cos(a), radius, w_img - radius - 1))
            cy = int(np.clip(v + reach * radius * np.sin(a), top, h_img - radius - 1))
            if all((cx - x) ** 2 + (cy - y) ** 2 >= (2.2 * radius) ** 2 for x, y in taken):
                return cx, cy
            best = best or (cx, cy)
    assert best is not None
    return best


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


def render_overlay(
    loc: Localization, min_width: int = 1280, suggestions: dict[int, str] | None = None
) -> NDArray[np.uint8]:
    """The overlay as a BGR ``uint8`` image, the frame enlarged by a whole factor to at least
    ``min_width`` pixels wide (a 640x480 frame becomes 1280x960, so small parts stay visible);
    ``suggestions``: detection id → the memory's guess, written beside its badge."""
    height = loc.height_m
    k = max(1, -(-min_width // height.shape[1]))
    tops = [d.height_m for d in loc.detections]
    img = colorize_height(height, max([0.03, *tops]))
    parts = np.zeros(height.shape, dtype=np.uint8)
    for det in loc.detections:
        cv2.drawContours(parts, [det.contour.reshape(-1, 1, 2)], -1, 1, thickness=cv2.FILLED)
    dim = parts == 0
    img[dim] = (img[dim] * 0.55).astype(np.uint8)
    for sup in loc.supports:
        tint = np.zeros(height.shape, dtype=np.uint8)
        cv2.drawContours(tint, [sup.contour.reshape(-1, 1, 2)], -1, 1, thickness=cv2.FILLED)
        on = (tint > 0) & dim
        img[on] = (0.6 * img[on] + 0.4 * np.array(SUPPORT_BGR)).astype(np.uint8)
    img = np.asarray(cv2.resize(img, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST), np.uint8)
    h_img, w_img = img.shape[:2]

    unit = max(h_img / 480.0, 1.0) * (0.75 if k > 1 else 1.0)
    line = max(1, round(2 * unit))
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
    radius = round(17 * unit)
    taken: list[tuple[int, int]] = []
    spots = []
    for det in loc.detections:
        pixel = ((det.pixel[0] + 0.5) * k - 0.5, (det.pixel[1] + 0.5) * k - 0.5)
        badge = _badge_centre(pixel, radius, taken, (h_img, w_img))
        taken.append(badge)
        spots.append(((round(pixel[0]), round(pixel[1])), badge))
    for (u, v), badge in spots:  # leader lines first, so no line crosses a badge
        cv2.line(img, (u, v), badge, _BLACK, line + 2, cv2.LINE_AA)
        cv2.line(img, (u, v), badge, _WHITE, line, cv2.LINE_AA)
        cv2.circle(img, (u, v), max(2, round(4 * unit)), _BLACK, -1, cv2.LINE_AA)
        cv2.circle(img, (u, v), max(1, round(3 * unit)), _WHITE, -1, cv2.LINE_AA)
    for det, (_, (bx, by)) in zip(loc.detections, spots, strict=True):
        cv2.circle(img, (bx, by), radius, _BADGE, -1, cv2.LINE_AA)
        cv2.circle(img, (bx, by), radius, _WHITE, line, cv2.LINE_AA)
        label = str(det.id)
        s = scale if len(label) < 2 else 0.75 * scale
        (tw, th), _ = cv2.getTextSize(label, _FONT, s, thick)
        cv2.putText(img, label, (bx - tw // 2, by + th // 2), _FONT, s, _WHITE, thick, cv2.LINE_AA)
        guess = (suggestions or {}).get(det.id)
        if guess:
            _text(img, f"{guess}?", (bx + radius + 4, by + th // 2), 0.5 * unit, 1)

    banner = round(30 * unit)
    img[:banner] = (img[:banner] * 0.3).astype(np.uint8)
    _text(img, legend(loc), (round(8 * unit), round(21 * unit)), 0.6 * unit, max(1, round(unit)))
    return img


def write_overlay(
    loc: Localization, path: str | Path, suggestions: dict[int, str] | None = None
) -> Path:
    """Render :func:`render_overlay` to a PNG file."""
    path = Path(path)
    img = render_overlay(loc, suggestions=suggestions)
    if not cv2.imwrite(str(path), img, [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise PerceptionError(f"cannot write overlay image {path}")
    return path
