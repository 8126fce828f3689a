"""The operator's overlay picture."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from covillm.camera.base import DepthFrame
from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import d435_640x480
from covillm.perception.errors import PerceptionError
from covillm.perception.localize import Localization, localize
from covillm.perception.overlay import (
    badge_layout,
    colorize_height,
    legend,
    place_badges,
    render_overlay,
    write_overlay,
)

INTR = d435_640x480()


@pytest.fixture(scope="module")
def loc() -> Localization:
    depth = np.full((480, 640), 400, np.uint16)
    depth[100:140, 100:140] = 350
    depth[300:330, 400:420] = 380
    depth[200:210, 500:503] = 0
    return localize(DepthFrame(depth=depth, intrinsics=INTR), LocalizationSettings())


def test_a_640x480_frame_is_drawn_at_twice_its_size(loc) -> None:
    img = render_overlay(loc)
    assert img.shape == (960, 1280, 3) and img.dtype == np.uint8
    assert render_overlay(loc, min_width=640).shape == (480, 640, 3)


def test_parts_are_outlined_and_bright_against_a_dimmed_table(loc) -> None:
    img = render_overlay(loc, min_width=640).astype(int)
    white = (img == 255).all(axis=2)
    for det in loc.detections:
        x, y, w, h = cv2.boundingRect(det.contour.reshape(-1, 1, 2))
        ring = white[y - 2 : y + h + 3, x - 2 : x + w + 3]
        assert ring.any()
    inside = img[115:125, 110:120].sum(axis=2).mean()
    table = img[440:470, 20:60].sum(axis=2).mean()
    assert inside > 2 * table
    assert (img[205, 501] == 0).all()  # no depth: black


def test_the_legend_names_surface_model_and_count(loc) -> None:
    line = legend(loc)
    assert line.startswith("d_s 400 mm") or line.startswith("d_s 399 mm")
    assert "table plane" in line and line.endswith("| 2 parts")


def test_heights_run_blue_to_red_and_invalid_is_black() -> None:
    h = np.array([[0.0, 0.05, np.nan]])
    img = colorize_height(h, 0.05)
    assert img[0, 0, 0] > img[0, 0, 2]  # blue at the surface (BGR)
    assert img[0, 1, 2] > img[0, 1, 0]  # red at the top
    assert (img[0, 2] == 0).all()


def test_write_overlay_makes_a_png_or_a_clear_error(loc, tmp_path) -> None:
    path = write_overlay(loc, tmp_path / "o.png")
    assert cv2.imread(str(path)).shape == (960, 1280, 3)
    with pytest.raises(PerceptionError, match="cannot write"):
        write_overlay(loc, tmp_path / "missing" / "o.png")


def _assert_badges_are_clear(badges, parts: np.ndarray) -> None:
    """No two badge discs overlap, and no badge disc covers a part pixel."""
    h, w = parts.shape
    yy, xx = np.mgrid[0:h, 0:w]
    for i, a in enumerate(badges):
        for b in badges[i + 1 :]:
            d = np.hypot(a.centre[0] - b.centre[0], a.centre[1] - b.centre[1])
            assert d >= a.radius + b.radius, (a, b)
        disc = (xx - a.centre[0]) ** 2 + (yy - a.centre[1]) ** 2 <= a.radius**2
        assert not (disc & parts).any(), a
        x, y = a.centre
        assert a.radius <= x < w - a.radius and a.radius <= y < h - a.radius


def _parts_mask(loc: Localization, shape: tuple[int, int], k: int) -> np.ndarray:
    mask = np.zeros(loc.height_m.shape, np.uint8)
    for det in loc.detections:
        cv2.drawContours(mask, [det.contour.reshape(-1, 1, 2)], -1, 1, thickness=cv2.FILLED)
    big = cv2.resize(mask, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST)
    assert big.shape == shape
    return big > 0


def test_one_badge_per_part_on_the_table_beside_it(loc) -> None:
    badges = badge_layout(loc)
    assert [b.id for b in badges] == [d.id for d in loc.detections]
    _assert_badges_are_clear(badges, _parts_mask(loc, (960, 1280), 2))
    for b in badges:  # beside its part: within a few radii of the centroid
        assert np.hypot(b.centre[0] - b.anchor[0], b.centre[1] - b.anchor[1]) < 8 * b.radius


def test_crowded_parts_get_badges_that_neither_overlap_nor_hide_a_part() -> None:
    depth = np.full((480, 640), 400, np.uint16)
    for i in range(5):  # five small pins in a tight row, as on a cluttered table
        x = 250 + 28 * i
        depth[230:250, x : x + 16] = 370
    loc = localize(DepthFrame(depth=depth, intrinsics=INTR), LocalizationSettings())
    assert len(loc.detections) == 5
    badges = badge_layout(loc)
    _assert_badges_are_clear(badges, _parts_mask(loc, (960, 1280), 2))


def test_place_badges_never_covers_blocked_pixels_while_room_is_left() -> None:
    parts = np.zeros((200, 300), bool)
    parts[50:150, 50:250] = True  # one big part; anchors deep inside it
    centres = place_badges(parts, [(150, 100)] * 6, radius=12, gap=3, top=10)
    yy, xx = np.mgrid[0:200, 0:300]
    for i, (x, y) in enumerate(centres):
        assert not (parts & ((xx - x) ** 2 + (yy - y) ** 2 <= 15**2)).any()
        for x2, y2 in centres[i + 1 :]:
            assert np.hypot(x - x2, y - y2) >= 27
        assert y >= 10 + 12


def test_the_real_tabletop01_labels_do_not_pile_up(shared_dir) -> None:
    from bench.real_frames import load_frame

    frame = load_frame(shared_dir / "data" / "realsense", "tabletop01")
    real = localize(frame, LocalizationSettings())
    assert len(real.detections) >= 10
    badges = badge_layout(real)
    assert len(badges) == len(real.detections)
    _assert_badges_are_clear(badges, _parts_mask(real, (720, 1280), 1))
