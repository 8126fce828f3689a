"""Supports: a platform or tray is found, never detected, and parts are measured from it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from covillm.config import LocalizationSettings
from covillm.perception.detections import read_detections
from covillm.perception.localize import localize, save_localization
from tests.perception.scenes_flat import Canvas


def _platform(height: float = 0.05, tilt_deg: float = 0.0) -> Canvas:
    c = Canvas(seed=1)
    c.block((150, 120, 330, 300), height, tilt_deg)  # ~190 x 190 mm at 0.35 m
    c.disc((200, 170), 10, 0.020)  # a gear-sized disc on the platform
    c.disc((280, 250), 5, 0.050)  # a pin on the platform
    c.disc((450, 240), 12, 0.020)  # a gear beside it on the table
    return c


@pytest.mark.parametrize(("height", "tilt"), [(0.02, 0.0), (0.05, 3.0), (0.08, 5.0)])
def test_platform_is_a_support_not_a_part(height: float, tilt: float) -> None:
    loc = localize(_platform(height, tilt).frame(), LocalizationSettings())
    assert len(loc.supports) == 1
    s = loc.supports[0]
    assert s.kind == "platform"
    assert s.height_m == pytest.approx(height, abs=0.006)
    assert np.degrees(s.tilt_rad) == pytest.approx(tilt, abs=1.5)
    pixels = sorted((round(d.pixel[0]), round(d.pixel[1])) for d in loc.detections)
    assert len(pixels) == 3, pixels
    on = {d.support for d in loc.detections}
    assert on == {1, None}
    by_u = sorted(loc.detections, key=lambda d: d.pixel[0])
    # heights from the support under each part, not from the table
    assert by_u[0].height_m == pytest.approx(0.020, abs=0.004)
    assert by_u[1].height_m == pytest.approx(0.050, abs=0.004)
    assert by_u[2].height_m == pytest.approx(0.020, abs=0.004)


def test_without_supports_the_platform_is_one_big_part() -> None:
    """The issue's failure, kept reachable with ``supports = false``."""
    loc = localize(_platform().frame(), LocalizationSettings(supports=False))
    assert not loc.supports
    assert max(d.area_px for d in loc.detections) > 20_000


def test_tray_walls_are_no_parts() -> None:
    c = Canvas(seed=2)
    c.ring((140, 110, 360, 300), 6, 0.025, 0.003)
    c.disc((230, 200), 10, 0.020)
    c.disc((300, 240), 5, 0.050)
    loc = localize(c.frame(), LocalizationSettings())
    assert [s.kind for s in loc.supports] == ["tray"]
    assert len(loc.detections) == 2
    assert all(d.support == 1 for d in loc.detections)


def test_a_tall_pin_overhanging_the_edge_is_a_part_not_a_rim() -> None:
    """A standing pin near a platform's edge: in the image its top reaches past the outline,
    so it lies in the rim band; it meets the outline along ~10 px, not along a side."""
    c = Canvas(seed=4)
    c.block((150, 120, 330, 300), 0.04)
    c.disc((154, 210), 6, 0.050)  # top overhangs the platform's left edge
    c.disc((260, 200), 10, 0.020)
    loc = localize(c.frame(), LocalizationSettings())
    assert [s.kind for s in loc.supports] == ["platform"]
    assert len(loc.detections) == 2, [d.pixel for d in loc.detections]
    pin = min(loc.detections, key=lambda d: d.pixel[0])
    assert pin.pixel == pytest.approx((153.5, 210.0), abs=2.0)
    assert pin.height_m == pytest.approx(0.050, abs=0.004)


def test_parts_standing_on_a_platform_count_as_its_top() -> None:
    """Four gears hide ~30 % of a 0.027 m² platform, leaving 0.019 m² of flat top in view, under
    ``support_min_area_m2``: the top's outline holds them, so its area is the platform's."""
    c = Canvas(seed=5)
    c.block((150, 120, 330, 300), 0.05)
    for centre in ((195, 165), (285, 165), (195, 255), (285, 255)):
        c.disc(centre, 28, 0.020)
    loc = localize(c.frame(), LocalizationSettings())
    assert [s.kind for s in loc.supports] == ["platform"]
    assert loc.supports[0].area_m2 == pytest.approx(0.027, abs=0.002)
    assert len(loc.detections) == 4
    assert all(d.support == 1 for d in loc.detections)
    assert all(d.height_m == pytest.approx(0.020, abs=0.004) for d in loc.detections)


def test_small_regions_are_never_supports() -> None:
    c = Canvas(seed=3)
    c.block((300, 200, 370, 270), 0.02)  # ~70 x 70 mm: a big part, not a support
    loc = localize(c.frame(), LocalizationSettings())
    assert not loc.supports
    assert len(loc.detections) == 1


def test_supports_in_detections_json_and_old_files_still_read(tmp_path) -> None:
    loc = localize(_platform().frame(), LocalizationSettings())
    json_path, png = save_localization(loc, tmp_path)
    data = json.loads(json_path.read_text())
    assert data["supports"][0]["kind"] == "platform"
    assert sum("support_id" in d for d in data["detections"]) == 2
    back = read_detections(json_path)
    assert back.supports[0].id == 1
    assert png.stat().st_size > 0
    # a file without the new fields (as written before supports existed) reads as before
    del data["supports"]
    for d in data["detections"]:
        d.pop("support_id", None)
    json_path.write_text(json.dumps(data))
    assert read_detections(json_path).supports == []


def test_no_support_leaves_the_file_unchanged(tmp_path) -> None:
    c = Canvas(seed=4)
    c.disc((300, 240), 12, 0.02)
    json_path, _ = save_localization(localize(c.frame(), LocalizationSettings()), tmp_path)
    data = json.loads(json_path.read_text())
    assert "supports" not in data and all("support_id" not in d for d in data["detections"])


def test_outlines_after_a_support_match_a_full_recount() -> None:
    """Only the footprint's box is searched again for contours; the result is the same set
    as finding every outer contour of the new mask."""
    import cv2

    from covillm.perception.mask import outer_contours
    from covillm.perception.supports import _outlines_after

    mask = np.zeros((120, 160), np.uint8)
    cv2.rectangle(mask, (40, 30), (120, 90), 255, -1)  # the support's region
    cv2.circle(mask, (15, 15), 6, 255, -1)  # other regions, inside and outside its box
    cv2.circle(mask, (140, 100), 8, 255, -1)
    before = outer_contours(mask)
    foot = np.zeros((61, 81), np.uint8)
    foot[:, :] = 1
    out = mask.copy()
    out[30:91, 40:121] = 0
    cv2.circle(out, (60, 50), 7, 255, -1)  # the parts left on it
    cv2.circle(out, (100, 70), 5, 255, -1)
    got = _outlines_after(out, before, [(foot, 40, 30)])

    def key(cs):
        return sorted((*map(tuple, c.reshape(-1, 2)[:3]), len(c)) for c in cs)

    assert key(got) == key(outer_contours(out))
