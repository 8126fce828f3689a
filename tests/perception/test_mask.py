"""ROI, valid set, the binary mask, the opening, border background."""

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
    valid_mask,
    valid_mask_raw,
)
from covillm.perception.steps import split_at_steps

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


def test_a_nan_marked_height_needs_no_valid_mask_pass() -> None:
    """``nan_marked``: the heights are NaN wherever the depth is invalid, so the comparison
    alone is ``M_b``, the same as with the valid mask multiplied in."""
    rng = np.random.default_rng(0)
    height = rng.uniform(-0.01, 0.05, (120, 160)).astype(np.float32)
    valid = rng.random((120, 160)) > 0.1
    marked = np.where(valid, height, np.nan).astype(np.float32)
    s = LocalizationSettings(morph_open_px=0)
    assert np.array_equal(
        binary_mask(marked, valid, s, INTR.fx, nan_marked=True),
        binary_mask(height, valid, s, INTR.fx),
    )
