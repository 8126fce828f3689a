"""Touching parts are separated by shape; a single part never is."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from covillm.config import LocalizationSettings
from covillm.perception.localize import localize
from covillm.perception.separate import basins, separate_touching, top_layer
from tests.perception.scenes_flat import Canvas


def n_regions(mask: np.ndarray) -> int:
    return len(cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0])


def _filled(draw) -> np.ndarray:
    img = np.zeros((120, 160), np.uint8)
    draw(img)
    return img


@pytest.mark.parametrize(("r1", "r2", "gap"), [(5, 5, 0), (6, 12, 0), (12, 12, -1), (5, 22, 0)])
def test_two_touching_discs_of_one_height_are_two_parts(r1: int, r2: int, gap: float) -> None:
    c = Canvas(seed=5)
    c.disc((250, 240), r1, 0.02)
    c.disc((250 + r1 + r2 + gap, 240), r2, 0.02)
    on = localize(c.frame(), LocalizationSettings())
    off = localize(c.frame(), LocalizationSettings(shape_split=False))
    assert len(off.detections) == 1
    assert len(on.detections) == 2


@pytest.mark.parametrize("shape", ["gear", "square", "capsule", "rect"])
def test_a_single_part_is_never_split(shape: str) -> None:
    def draw(img: np.ndarray) -> None:
        if shape == "gear":  # a ring: the bore is no boundary
            cv2.circle(img, (80, 60), 30, 1, -1)
            cv2.circle(img, (80, 60), 6, 0, -1)
        elif shape == "square":
            cv2.rectangle(img, (60, 40), (100, 80), 1, -1)
        elif shape == "capsule":  # a standing pin seen with its side: top, side, base
            cv2.circle(img, (60, 60), 9, 1, -1)
            cv2.circle(img, (95, 60), 7, 1, -1)
            cv2.fillConvexPoly(img, np.array([[60, 51], [95, 53], [95, 67], [60, 69]]), 1)
        else:
            cv2.rectangle(img, (30, 50), (130, 66), 1, -1)

    img = _filled(draw)
    outline = cv2.findContours(img, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0][0]
    filled = np.zeros_like(img)
    cv2.drawContours(filled, [outline], -1, 1, -1)
    assert basins(filled, 0.8, 30.0).max() == 1


def test_a_figure_eight_is_two_basins() -> None:
    def draw(img: np.ndarray) -> None:
        cv2.circle(img, (55, 60), 20, 1, -1)
        cv2.circle(img, (96, 60), 20, 1, -1)

    assert basins(_filled(draw), 0.8, 30.0).max() == 2


def test_gear_with_a_bore_in_the_depth_is_one_detection() -> None:
    c = Canvas(seed=6)
    c.disc((300, 240), 24, 0.02, hole_px=5)
    loc = localize(c.frame(), LocalizationSettings())
    assert len(loc.detections) == 1


def test_two_tall_pins_with_their_sides_in_view_are_two_parts() -> None:
    """Two standing pins (50 mm) side by side, seen at an angle: their sides, 42 mm high next
    to the tops, fill the neck between them; the top layer keeps the tops only."""
    h = np.zeros((60, 80), np.float32)
    cv2.circle(h, (30, 30), 7, 0.042, -1, lineType=cv2.LINE_8)  # sides, offset from the tops
    cv2.circle(h, (46, 30), 9, 0.042, -1, lineType=cv2.LINE_8)
    cv2.rectangle(h, (30, 24), (46, 36), 0.042, -1)
    cv2.circle(h, (30, 34), 7, 0.050, -1, lineType=cv2.LINE_8)  # the tops
    cv2.circle(h, (46, 34), 9, 0.050, -1, lineType=cv2.LINE_8)
    filled = (h > 0).astype(np.uint8)
    lab = basins(top_layer(filled, h), 0.8, 30.0, filled > 0)
    assert lab.max() == 2


def _gear_and_leaning_pin() -> tuple[np.ndarray, np.ndarray]:
    """A gear (20 mm, r 18 px) and, tangent to it, a standing pin seen at an angle: its side a
    slope from 22 mm at the gear up to its 50 mm top (r 6 px): no depth step where they meet,
    and the top layer holds the pin's top only."""
    h = np.zeros((80, 120), np.float32)
    cv2.circle(h, (40, 40), 18, 0.020, -1)
    for x in range(64, 81):  # the side, rising along +x
        cv2.circle(h, (x, 40), 6, 0.022 + (0.050 - 0.022) * (x - 64) / 16, -1)
    mask = np.where(h > 0.008, 255, 0).astype(np.uint8)
    return mask, h


def test_a_gear_under_a_leaning_pin_is_split_by_the_whole_region() -> None:
    mask, h = _gear_and_leaning_pin()
    assert basins(top_layer((mask > 0).astype(np.uint8), h), 0.8, 30.0).max() == 1
    out, _ = separate_touching(mask, h, LocalizationSettings(), 1.0)
    assert n_regions(out) == 2
    off, _ = separate_touching(mask, h, LocalizationSettings(shape_split=False), 1.0)
    assert n_regions(off) == 1



# A gear's top against a pin's, from dev seed 5001 (touching): its peaks' plateaus turned on the
# last bits of OpenCV's precise distance transform, which change from call to call.
_GEAR_AND_PIN = [
    "........#######.........",
    "......##########........",
    "....##############......",
    "...################.....",
    "...#################....",
    "..###################...",
    ".#####################..",
    ".#####################..",
    "#######################.",
    "#######################.",
    "########################",
    "########################",
    "########################",
    "########################",
    ".#######################",
    ".#######################",
    "..######################",
    "..######################",
    "...####################.",
    "...###################..",
    "....##################..",
    ".....################...",
    "......##############....",
    "........##########......",
    "......##########........",
    ".....#########..........",
    ".....#########..........",
    "......#########.........",
    "......##########........",
    ".......##########.......",
    "........#########.......",
    "........##########......",
    ".........##########.....",
    ".........##########.....",
    "..........##########....",
    "...........##########...",
    "...........##########...",
    "............#########...",
    "............#########...",
    ".............########...",
    "..............######....",
    "...............####.....",
]


def test_the_exact_distance_is_the_euclidean_one_and_the_same_on_every_call() -> None:
    from scipy import ndimage

    from covillm.perception.separate import exact_distance

    shape = np.array([[c == "#" for c in row] for row in _GEAR_AND_PIN], dtype=np.uint8)
    pad = np.pad(shape, 1)
    first = exact_distance(pad)
    assert np.array_equal(first, ndimage.distance_transform_edt(pad).astype(np.float32))
    for _ in range(30):
        assert np.array_equal(exact_distance(pad), first)


def test_basins_are_the_same_on_every_call() -> None:
    shape = np.array([[c == "#" for c in row] for row in _GEAR_AND_PIN], dtype=np.uint8)
    first = basins(shape, LocalizationSettings().shape_neck_ratio, 30.0)
    for _ in range(30):
        assert np.array_equal(basins(shape, LocalizationSettings().shape_neck_ratio, 30.0), first)


def _recorded(name: str) -> tuple[np.ndarray, np.ndarray, float]:
    """The mask and heights ``separate_touching`` got on a twin dev frame (a crop of it)."""
    from pathlib import Path

    data = np.load(Path(__file__).parent / "data" / f"{name}.npz")
    return data["mask"], data["height"], float(data["area_scale"])


def _pieces(mask: np.ndarray) -> int:
    return int(cv2.connectedComponents((mask > 0).astype(np.uint8), connectivity=8)[0]) - 1


def test_two_gears_are_split_when_the_top_layer_split_leaves_a_fragment() -> None:
    """Dev touching seed 5006: the medium and the big gear, one region. The top layer's basins
    give out the pixels below it in two fragments (no convex piece), the whole region's basins
    split it cleanly: that is tried too."""
    mask, height, scale = _recorded("touching_gear_gear")
    out, _ = separate_touching(mask, height, LocalizationSettings(), scale)
    assert _pieces(mask) == 1
    assert _pieces(out) == 2


def test_a_gear_with_a_pin_leaning_over_it_is_not_split() -> None:
    """Dev touching seed 8010: the pin stands in front of the small gear in the image, and the
    gear's region is a disc with a bite whose two lobes look like two convex parts. With the
    taller pin's pixels added the region is convex: one gear."""
    mask, height, scale = _recorded("touching_gear_under_pin")
    out, _ = separate_touching(mask, height, LocalizationSettings(), scale)
    assert _pieces(out) == _pieces(mask)


def test_a_small_gear_under_a_pins_sloping_side_is_split_off_at_its_plateau() -> None:
    """Dev touching seed 5007: the small pin's side, seen at an angle, slopes down onto the
    small gear's top: no depth step, and no neck (the side's strip is as wide where it meets
    the disc). The gear's top is a plateau 30 mm below the pin's: two parts."""
    mask, height, scale = _recorded("touching_gear_pin_side")
    out, _ = separate_touching(mask, height, LocalizationSettings(), scale)
    assert _pieces(out) == _pieces(mask) + 1


@pytest.mark.parametrize("shape", ["gear", "pin"])
def test_a_single_part_has_no_plateau_below_its_top(shape: str) -> None:
    from covillm.perception.separate import plateau_split

    yy, xx = np.mgrid[0:60, 0:60]
    if shape == "gear":  # 20 mm disc, bore down to the table
        r = np.hypot(yy - 30, xx - 30)
        filled = (r <= 12).astype(np.uint8)
        heights = np.where(r <= 5, 0.002, 0.020).astype(np.float32)
    else:  # a 50 mm pin and its side seen at an angle: a slope of 2 mm per pixel
        filled = ((xx >= 10) & (xx < 45) & (yy >= 25) & (yy < 35)).astype(np.uint8)
        heights = np.clip(0.050 - 0.002 * np.maximum(xx - 20, 0), 0.0, 0.05).astype(np.float32)
    assert plateau_split(filled, heights, 0.008, 150.0).max() == 1


def test_the_exact_distance_holds_far_from_any_zero() -> None:
    """float32 squares: exact up to 2²⁴, far beyond any region's distances."""
    from scipy import ndimage

    from covillm.perception.separate import exact_distance

    rng = np.random.default_rng(0)
    binary = np.pad((rng.random((300, 400)) > 0.002).astype(np.uint8), 1)
    assert np.array_equal(
        exact_distance(binary), ndimage.distance_transform_edt(binary).astype(np.float32)
    )
