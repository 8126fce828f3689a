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
from covillm.perception.overlay import colorize_height, legend, render_overlay, write_overlay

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
