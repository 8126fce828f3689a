"""Touching parts of different heights split at the depth step between them."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from covillm.config import LocalizationSettings
from covillm.geometry.intrinsics import d435_640x480
from covillm.perception.steps import split_at_steps

INTR = d435_640x480()
SHAPE = (INTR.height, INTR.width)


def n_regions(mask: np.ndarray) -> int:
    return len(cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0])


def _touching(tall: float, low: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    depth = np.full(SHAPE, 0.40)
    depth[200:240, 200:230] = 0.40 - tall
    depth[200:240, 230:290] = 0.40 - low
    valid = np.ones(SHAPE, bool)
    mask = np.where(depth < 0.392, 255, 0).astype(np.uint8)
    return depth, valid, mask


def test_touching_parts_of_different_heights_are_split_at_the_step() -> None:
    depth, valid, mask = _touching(0.050, 0.020)
    s = LocalizationSettings()
    assert n_regions(mask) == 1
    split = split_at_steps(mask, depth, valid, s, INTR.fx, 10, 0.40 - depth)
    assert n_regions(split) == 2
    assert np.count_nonzero(split) >= 0.95 * np.count_nonzero(mask)
    off_s = LocalizationSettings(step_split_m=0.0)
    off = split_at_steps(mask, depth, valid, off_s, INTR.fx, 10, 0.40 - depth)
    assert np.array_equal(off, mask)
    depth, valid, mask = _touching(0.024, 0.020)  # a 4 mm step stays one region
    assert n_regions(split_at_steps(mask, depth, valid, s, INTR.fx, 10, 0.40 - depth)) == 1


def test_a_gear_hub_stays_inside_its_gear() -> None:
    depth = np.full(SHAPE, 0.40)
    yy, xx = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]]
    r2 = (xx - 320) ** 2 + (yy - 240) ** 2
    depth[r2 <= 30**2] = 0.39  # 10 mm disc
    depth[r2 <= 10**2] = 0.38  # 20 mm hub: a 10 mm step, above step_split_m
    valid = np.ones(SHAPE, bool)
    mask = np.where(depth < 0.392, 255, 0).astype(np.uint8)
    split = split_at_steps(mask, depth, valid, LocalizationSettings(), INTR.fx, 10, 0.40 - depth)
    assert n_regions(split) == 1  # the hub is nested: outer contours see one gear


def test_a_small_lower_lobe_stays_with_its_object_and_a_small_tall_pin_does_not() -> None:
    depth = np.full(SHAPE, 0.40)
    depth[200:260, 200:260] = 0.35  # a 50 mm object, 3600 px
    depth[225:233, 260:268] = 0.38  # a 20 mm lobe of 64 px, below split_min_px
    depth[300:360, 300:360] = 0.38  # a 20 mm gear-like block
    depth[325:333, 360:368] = 0.35  # a 50 mm pin of 64 px against it
    valid = np.ones(SHAPE, bool)
    mask = np.where(depth < 0.392, 255, 0).astype(np.uint8)
    s = LocalizationSettings(split_min_px=150.0)
    split = split_at_steps(mask, depth, valid, s, INTR.fx, 150.0, 0.40 - depth)
    assert n_regions(split[190:270, 190:280]) == 1
    assert n_regions(split[290:370, 290:380]) == 2


def test_separate_parts_with_one_core_each_come_back_unsplit() -> None:
    """Two blocks apart: each region holds one core, so the mask is returned as it is."""
    depth = np.full(SHAPE, 0.40)
    depth[100:160, 100:160] = 0.37
    depth[100:160, 300:360] = 0.35
    mask = np.where(depth < 0.392, 255, 0).astype(np.uint8)
    valid = np.ones(SHAPE, bool)
    out = split_at_steps(mask, depth, valid, LocalizationSettings(), INTR.fx, 10, 0.40 - depth)
    assert out is mask


@pytest.mark.parametrize("scale", [0.001, 0.0001, 0.00025])
def test_step_cores_on_raw_depth_are_the_float_ones_bit_for_bit(scale: float) -> None:
    """The uint16 path (window min / max of raw values and a tabulated step limit) must cut the
    same pixels as the float32 metres path, steps right at ``step_split_m`` included."""
    from covillm.perception.mask import metres
    from covillm.perception.steps import _core, _core_of

    rng = np.random.default_rng(int(scale * 1e5))
    split = 0.008
    step = round(split / scale)
    for _ in range(10):
        raw = (0.4 / scale + rng.integers(0, step // 3, (40, 50))).astype(np.uint16)
        raw[:, 25:] += np.uint16(rng.integers(step - 2, step + 3))
        raw[rng.random(raw.shape) < 0.1] = 0
        valid = raw > 0
        inside = rng.random(raw.shape) < 0.7
        for k in (3, 5):
            fast = _core_of(inside, raw, valid, k, split, scale)
            slow = _core(inside, metres(raw, scale), valid, k, split)
            assert np.array_equal(fast, slow)
            assert not fast.all() and fast.any()  # the steps are cut, the flats kept


def test_localize_on_raw_depth_splits_touching_parts_as_on_metres() -> None:
    depth, valid, mask = _touching(0.05, 0.02)
    raw = np.round(depth / INTR.depth_scale).astype(np.uint16)
    s = LocalizationSettings(surface="mode")
    metres_split = split_at_steps(mask, raw * INTR.depth_scale, valid, s, INTR.fx, 10, 0.4 - depth)
    raw_split = split_at_steps(mask, raw, valid, s, INTR.fx, 10, 0.4 - depth, INTR.depth_scale)
    assert np.array_equal(raw_split, metres_split)
    assert n_regions(raw_split) == 2


def test_a_side_face_split_off_at_a_step_rejoins_its_part() -> None:
    """A tall pin's side seen at an angle: a slope of 3.5 mm per row (gentle enough to pass the
    3 px window test, so it is a core of its own) below a 50 mm top. It has no top face (its
    top layer is two rows), so it is no part; a flat lower block beside a pin still is."""
    height = np.zeros(SHAPE)
    height[200:214, 300:314] = 0.050  # the pin's top, 14 x 14 px
    for row in range(10):  # its side: 40 mm at the top, 3.5 mm lower each row
        height[214 + row, 300:314] = 0.040 - 0.0035 * row
    depth = 0.40 - height
    valid = np.ones(SHAPE, bool)
    mask = np.where(height > 0.008, 255, 0).astype(np.uint8)
    s = LocalizationSettings()
    assert n_regions(mask) == 1
    out = split_at_steps(mask, depth, valid, s, INTR.fx, 10, height)
    assert n_regions(out) == 1
    assert np.count_nonzero(out) == np.count_nonzero(mask)
    depth, valid, mask = _touching(0.050, 0.020)  # a flat lower part keeps its own top
    assert n_regions(split_at_steps(mask, depth, valid, s, INTR.fx, 10, 0.40 - depth)) == 2


def _pin_with_side(side_top: float, rows: int, fall: float) -> np.ndarray:
    """Heights: a 50 mm pin's top (14 x 14 px) and below it in the image its side, split off at
    a depth step: three near-flat rows at ``side_top`` (a top layer 3 px wide), then ``rows``
    rows falling by ``fall`` each."""
    height = np.zeros(SHAPE)
    height[200:214, 300:314] = 0.050
    for row in range(3):
        height[214 + row, 300:314] = side_top - 0.001 * row
    for row in range(rows):
        height[217 + row, 300:314] = side_top - 0.002 - fall * (row + 1)
    return height


def test_a_sloping_side_that_rises_to_a_taller_top_rejoins_it() -> None:
    """The side passes the flat-top test (its top layer is 3 rows), but it is a slope (median
    far below its top) whose top layer lines the taller pin: it is the pin's side."""
    s = LocalizationSettings()
    height = _pin_with_side(0.036, 8, 0.003)
    mask = np.where(height > 0.008, 255, 0).astype(np.uint8)
    out = split_at_steps(mask, 0.40 - height, np.ones(SHAPE, bool), s, INTR.fx, 10, height)
    assert n_regions(out) == 1
    flat = _pin_with_side(0.036, 8, 0.0)  # the same piece, flat: a lower part of its own
    mask = np.where(flat > 0.008, 255, 0).astype(np.uint8)
    out = split_at_steps(mask, 0.40 - flat, np.ones(SHAPE, bool), s, INTR.fx, 10, flat)
    assert n_regions(out) == 2


def _two_cores_in_box(mask, box, depth, valid, k, split, scale) -> bool:  # type: ignore[no-untyped-def]
    """The per-box reference: the cores of the box grown by the window, on their own."""
    from covillm.perception.steps import _core_of

    x, y, w, h = box
    rows = slice(max(y - k, 0), min(y + h + k, mask.shape[0]))
    cols = slice(max(x - k, 0), min(x + w + k, mask.shape[1]))
    core = _core_of(mask[rows, cols] > 0, depth[rows, cols], valid[rows, cols], k, split, scale)
    return int(cv2.connectedComponents(core.view(np.uint8), connectivity=8)[0]) > 2


@pytest.mark.parametrize("seed", range(6))
def test_the_mosaic_precheck_answers_as_each_box_on_its_own(seed: int) -> None:
    """All regions' boxes checked in one mosaic give, box by box and for any set of boxes, the
    answer of that box computed alone (steps, invalid pixels and image edges included)."""
    from covillm.perception.steps import _any_two_cores

    rng = np.random.default_rng(seed)
    scale, split = 0.001, 0.008
    raw = np.full((120, 160), 400, np.uint16)
    mask = np.zeros(raw.shape, np.uint8)
    for cy in range(0, 120, 40):  # one block per 40 px cell, some cut by the image edge
        for cx in range(0, 160, 40):
            x, y = cx + int(rng.integers(-4, 12)), cy + int(rng.integers(-4, 12))
            w, h = int(rng.integers(6, 30)), int(rng.integers(6, 30))
            box = np.s_[max(y, 0) : y + h, max(x, 0) : x + w]
            raw[box] = 400 - rng.integers(10, 40)
            if rng.random() < 0.3:  # a step inside: two cores
                raw[max(y, 0) : y + h, max(x, 0) : x + w // 2] -= np.uint16(12)
            mask[box] = 255
    raw[rng.random(raw.shape) < 0.03] = 0
    valid = raw > 0
    mask[~valid] = 0
    boxes = [cv2.boundingRect(c) for c in cv2.findContours(
        mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0]]
    alone = [_two_cores_in_box(mask, b, raw, valid, 3, split, scale) for b in boxes]
    assert any(alone) and not all(alone)  # both answers occur
    for b, want in zip(boxes, alone, strict=True):
        assert _any_two_cores(mask, [b], raw, valid, 3, split, scale) == want
    for _ in range(10):
        pick = [b for b in boxes if rng.random() < 0.5]
        want = any(a for b, a in zip(boxes, alone, strict=True) if b in pick)
        assert _any_two_cores(mask, pick, raw, valid, 3, split, scale) == want
