"""ROI, valid set, the binary mask, the opening, splitting at depth steps, border background."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from covillm.camera.base import DepthFrame
from covillm.config import LocalizationSettings
from covillm.errors import CovillmError
from covillm.geometry.intrinsics import d435_640x480
from covillm.perception.errors import PerceptionError
from covillm.perception.localize import localize
from covillm.perception.mask import (
    binary_mask,
    border_fraction,
    drop_border_regions,
    kernel_px,
    raw_bounds,
    roi_box,
    split_at_steps,
    valid_mask,
    valid_mask_raw,
)

INTR = d435_640x480()
SHAPE = (INTR.height, INTR.width)


def n_regions(mask: np.ndarray) -> int:
    return len(cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0])


def test_roi_defaults_to_the_whole_image_and_must_fit_inside() -> None:
    assert roi_box(SHAPE, LocalizationSettings()) == (0, 0, 640, 480)
    assert roi_box(SHAPE, LocalizationSettings(roi_px=(10, 20, 300, 400))) == (10, 20, 300, 400)
    with pytest.raises(PerceptionError, match="outside the 640x480") as err:
        roi_box(SHAPE, LocalizationSettings(roi_px=(0, 0, 700, 400)))
    assert isinstance(err.value, CovillmError)


def test_valid_set_is_the_roi_with_depth_strictly_inside_the_limits() -> None:
    depth = np.full(SHAPE, 0.4)
    depth[0, 0] = 0.15  # == d_min: not valid (strict)
    depth[0, 1] = 1.2  # == d_max: not valid
    depth[0, 2] = 0.0
    s = LocalizationSettings(roi_px=(0, 0, 320, 240))
    valid = valid_mask(depth, s)
    assert not valid[0, :3].any() and valid[0, 3]
    assert valid[:240, :320][1:, :].all() and not valid[240:, :].any() and not valid[:, 320:].any()


def test_no_valid_depth_is_a_clear_perception_error() -> None:
    with pytest.raises(PerceptionError, match="no valid depth in the ROI"):
        valid_mask(np.zeros(SHAPE), LocalizationSettings())
    frame = DepthFrame(depth=np.zeros(SHAPE, np.uint16), intrinsics=INTR)
    with pytest.raises(PerceptionError, match="no valid depth"):
        localize(frame, LocalizationSettings())
    far = DepthFrame(depth=np.full(SHAPE, 3000, np.uint16), intrinsics=INTR)
    with pytest.raises(PerceptionError, match=r"d_max 1\.2"):
        localize(far, LocalizationSettings())


def test_without_opening_the_mask_is_exactly_the_papers() -> None:
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 0.45, SHAPE)
    depth[rng.random(SHAPE) < 0.05] = 0.0
    s = LocalizationSettings(morph_open_px=0)
    valid = valid_mask(depth, s)
    d_s, h_m = 0.41, s.h_m
    mask = binary_mask(d_s - depth, valid, s, INTR.fx)
    paper = (depth < d_s - h_m) & (depth > s.d_min) & (depth < s.d_max)
    assert mask.dtype == np.uint8 and set(np.unique(mask)) <= {0, 255}
    assert np.array_equal(mask > 0, paper)


def test_opening_removes_specks_smaller_than_its_kernel() -> None:
    height = np.zeros(SHAPE)
    height[100:102, 100:102] = 0.05  # 2x2 speck
    height[200:210, 200:210] = 0.05  # 10x10 part
    valid = np.ones(SHAPE, bool)
    opened = binary_mask(height, valid, LocalizationSettings(morph_open_px=3), INTR.fx)
    assert not opened[100:102, 100:102].any()
    assert opened[201:209, 201:209].all()  # the elliptical kernel only rounds its corners
    raw = binary_mask(height, valid, LocalizationSettings(morph_open_px=0), INTR.fx)
    assert raw[100:102, 100:102].all()


def test_pixel_lengths_scale_with_the_focal_length() -> None:
    s = LocalizationSettings()
    assert kernel_px(3, 384.0, s) == 3
    assert kernel_px(3, 927.0, s) == 7
    assert kernel_px(4, 384.0, s) % 2 == 1
    assert kernel_px(1, 100.0, s) == 1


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


def test_background_along_the_edge_goes_and_a_part_standing_on_it_stays() -> None:
    depth = np.full(SHAPE, 0.40)
    depth[450:, :] = 0.385  # a 15 mm rim along the bottom edge
    depth[400:470, 300:340] = 0.34  # a 60 mm part standing against it
    depth[200:230, 100:130] = 0.38  # a part in the open
    depth[440:450, 500:560] = 0.390  # a low sliver on the rim's side
    valid = np.ones(SHAPE, bool)
    s = LocalizationSettings()
    regions = np.where(depth < 0.392, 255, 0).astype(np.uint8)
    pieces = split_at_steps(regions, depth, valid, s, INTR.fx, 10, 0.40 - depth)
    kept = drop_border_regions(pieces, regions, 0.40 - depth, (0, 0, 640, 480), s)
    assert kept[410:460, 305:335].all()  # the tall part
    assert kept[205:225, 105:125].all()  # the free part
    assert not kept[465:, :250].any()  # the rim
    assert not kept[440:450, 500:560].any()  # the sliver
    keep_all = LocalizationSettings(border_max_fraction=1.0)
    assert np.array_equal(
        drop_border_regions(pieces, regions, 0.40 - depth, (0, 0, 640, 480), keep_all), pieces
    )


def test_border_fraction_counts_outline_points_on_the_roi_edge() -> None:
    square = np.array([[0, 5], [5, 0], [5, 5], [5, 10]])
    assert border_fraction(square, (0, 0, 640, 480)) == pytest.approx(0.5)
    assert border_fraction(square + 50, (0, 0, 640, 480)) == 0.0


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


@pytest.mark.parametrize("scale", [0.001, 0.0001, 1e-3 / 3])
@pytest.mark.parametrize("roi", [None, (5, 7, 600, 400)])
def test_raw_valid_mask_is_the_float_one(scale: float, roi) -> None:
    """The range test on the raw image gives the float test's pixels, edges included."""
    s = LocalizationSettings(d_min=0.15, d_max=1.2, roi_px=roi)
    lo, hi = raw_bounds(scale, s)
    assert lo * scale > s.d_min >= (lo - 1) * scale
    assert hi * scale < s.d_max <= (hi + 1) * scale
    rng = np.random.default_rng(0)
    raw = rng.integers(0, int(1.5 / scale), SHAPE).astype(np.uint16)
    raw[:3, :8] = [[lo - 1, lo, lo + 1, hi - 1, hi, hi + 1, 0, 65535]] * 3
    np.testing.assert_array_equal(
        valid_mask_raw(raw, scale, s), valid_mask(raw.astype(np.float64) * scale, s)
    )


def test_raw_valid_mask_of_nothing_is_a_perception_error() -> None:
    with pytest.raises(PerceptionError, match="no valid depth"):
        valid_mask_raw(np.zeros(SHAPE, np.uint16), 0.001, LocalizationSettings())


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
    from covillm.perception.mask import _core, _core_of, metres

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
