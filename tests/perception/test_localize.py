"""localize() end to end on synthetic D435 frames with exact ground truth, raw and filtered."""

from __future__ import annotations

import json

import numpy as np
import pytest

from covillm.camera.base import DepthFrame
from covillm.camera.software import SoftwareDepthCamera
from covillm.config import LocalizationSettings
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain
from covillm.perception.detections import read_detections
from covillm.perception.errors import PerceptionError
from covillm.perception.localize import Localization, localize, save_localization
from tests.perception.synth import Part, Scene, burst, catalog_parts, make_scene

MAX_PIXEL_ERROR = 1.5
MAX_BASE_ERROR_M = 0.002


@pytest.fixture(scope="module")
def level() -> Scene:
    return make_scene(tilt_deg=0.0, seed=0)


@pytest.fixture(scope="module")
def tilted() -> Scene:
    return make_scene(tilt_deg=3.0, seed=1)


def _filtered(scene: Scene) -> DepthFrame:
    """A burst of 8 noisy views through the paper's librealsense chain (software device)."""
    with SoftwareDepthCamera(scene.frame.intrinsics, burst(scene, 8, seed=7)) as camera:
        return capture(
            camera, FilterChain.from_settings(), 8, T_base_flange=scene.frame.T_base_flange
        )


def _errors(scene: Scene, loc: Localization) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Per part: pixel and base errors of its nearest detection; and the unmatched detections."""
    truth_px, truth_base = scene.truth_pixels, scene.truth_base
    det_px = np.array([d.pixel for d in loc.detections])
    dist = np.linalg.norm(truth_px[:, None, :] - det_px[None, :, :], axis=2)
    nearest = dist.argmin(axis=1)
    px_err = dist[np.arange(len(truth_px)), nearest]
    base = np.array([loc.detections[k].base_m for k in nearest])
    base_err = np.linalg.norm(base - truth_base, axis=1)
    unmatched = sorted(set(range(len(det_px))) - set(nearest.tolist()))
    return px_err, base_err, unmatched


@pytest.mark.parametrize("which", ["level", "tilted", "level-filtered", "tilted-filtered"])
def test_every_catalog_part_is_found_accurately(which: str, request) -> None:
    scene: Scene = request.getfixturevalue(which.split("-")[0])
    frame = _filtered(scene) if which.endswith("filtered") else scene.frame
    loc = localize(frame, LocalizationSettings(), scene.T_flange_camera)
    assert len(loc.detections) == len(scene.parts) == 9
    px_err, base_err, unmatched = _errors(scene, loc)
    assert unmatched == []
    names = [p.name for p in scene.parts]
    assert px_err.max() <= MAX_PIXEL_ERROR, dict(zip(names, px_err, strict=True))
    assert base_err.max() <= MAX_BASE_ERROR_M, dict(zip(names, base_err, strict=True))
    assert loc.surface_depth_m == pytest.approx(0.40, abs=0.01)


def test_the_papers_constant_surface_works_level_and_fails_tilted(level, tilted) -> None:
    mode = LocalizationSettings(surface="mode")
    loc = localize(level.frame, mode, level.T_flange_camera)
    px_err, base_err, unmatched = _errors(level, loc)
    assert len(loc.detections) == 9 and unmatched == []
    assert px_err.max() <= MAX_PIXEL_ERROR and base_err.max() <= MAX_BASE_ERROR_M
    tilted_loc = localize(tilted.frame, mode, tilted.T_flange_camera)
    ok = len(tilted_loc.detections) == 9 and _errors(tilted, tilted_loc)[0].max() <= 1.5
    assert not ok


def test_ids_count_from_one_left_to_right(tilted) -> None:
    loc = localize(tilted.frame, LocalizationSettings(), tilted.T_flange_camera)
    assert [d.id for d in loc.detections] == list(range(1, 10))
    keys = [(d.pixel[0], d.pixel[1]) for d in loc.detections]
    assert keys == sorted(keys)


@pytest.mark.parametrize("pin", [("round 8", (0.008,)), ("round 16", (0.016,))])
def test_a_pin_touching_a_gear_is_its_own_detection(pin) -> None:
    name, size = pin
    parts = [
        Part("gear large", "gear", (0.062, 0.020), (0.40, 0.02), height=0.020),
        Part(name, "round", size, (0.40 + 0.031 + size[0] / 2 - 0.002, 0.02)),  # against its rim
    ]
    scene = make_scene(parts, tilt_deg=2.0, seed=3, shadow=False)  # no shadow between them
    loc = localize(scene.frame, LocalizationSettings(), scene.T_flange_camera)
    assert len(loc.detections) == 2
    px_err, base_err, _ = _errors(scene, loc)
    assert px_err.max() <= MAX_PIXEL_ERROR and base_err.max() <= MAX_BASE_ERROR_M
    off = LocalizationSettings(step_split_m=0.0, shape_split=False)
    merged = localize(scene.frame, off, scene.T_flange_camera)
    assert len(merged.detections) == 1


def test_base_positions_need_both_poses(level) -> None:
    with_both = localize(level.frame, LocalizationSettings(), level.T_flange_camera).to_file()
    assert all(d.base_m is not None for d in with_both.detections)
    assert with_both.frame.T_base_flange is not None
    no_hand_eye = localize(level.frame, LocalizationSettings()).to_file()
    assert all(d.base_m is None for d in no_hand_eye.detections)
    assert no_hand_eye.frame.T_base_flange is not None
    bare = DepthFrame(depth=level.frame.depth, intrinsics=level.frame.intrinsics)
    no_pose = localize(bare, LocalizationSettings(), level.T_flange_camera).to_file()
    assert all(d.base_m is None for d in no_pose.detections)
    assert no_pose.frame.T_base_flange is None


def test_the_detections_file_follows_the_contract(level, tmp_path) -> None:
    loc = localize(level.frame, LocalizationSettings(), level.T_flange_camera)
    json_path, png_path = save_localization(loc, tmp_path / "out")
    assert json_path.name == "detections.json" and png_path.name == "overlay.png"
    assert png_path.stat().st_size > 1000
    back = read_detections(json_path)
    assert back == loc.to_file()
    raw = json.loads(json_path.read_text())
    assert set(raw) == {"frame", "detections"}
    assert raw["frame"]["depth_scale"] == level.frame.intrinsics.depth_scale
    assert raw["frame"]["surface_depth_m"] == pytest.approx(loc.surface_depth_m)
    first = raw["detections"][0]
    assert set(first) == {"id", "pixel", "depth_m", "area_px", "bbox_px", "base_m"}
    det = loc.detections[0]
    assert det.mask(level.frame.depth.shape).sum() >= 0.9 * det.area_px
    assert det.contour.ndim == 2 and det.contour.shape[1] == 2


def test_an_invalid_pose_is_a_perception_error(level) -> None:
    with pytest.raises(PerceptionError, match="T_flange_camera"):
        localize(level.frame, LocalizationSettings(), np.ones((4, 4)))


def test_an_empty_table_gives_no_detections() -> None:
    scene = make_scene([], tilt_deg=2.5, seed=4)
    loc = localize(scene.frame, LocalizationSettings(), scene.T_flange_camera)
    assert loc.detections == []
    assert loc.to_file().detections == []


def test_the_catalog_layout_is_what_the_tests_claim() -> None:
    parts = catalog_parts()
    assert len(parts) == 9 and len({p.name for p in parts}) == 9
    off_axis = [np.hypot(p.xy[0] - 0.40, p.xy[1]) for p in parts]
    assert max(off_axis) > 0.15


def test_the_roi_limits_where_parts_are_looked_for(tilted) -> None:
    full = localize(tilted.frame, LocalizationSettings(), tilted.T_flange_camera)
    left = LocalizationSettings(roi_px=(0, 0, 260, 480))  # the left column of parts only
    half = localize(tilted.frame, left, tilted.T_flange_camera)
    assert 0 < len(half.detections) < len(full.detections)
    assert len(half.detections) == 3 and all(d.pixel[0] < 260 for d in half.detections)
    assert {round(d.pixel[0]) for d in half.detections} <= {
        round(d.pixel[0]) for d in full.detections if d.pixel[0] < 260
    }


def test_the_papers_algorithm_is_one_setting_away(level) -> None:
    paper = LocalizationSettings(
        surface="mode", step_split_m=0.0, border_max_fraction=1.0, centroid="contour",
        supports=False, shape_split=False,
    )
    loc = localize(level.frame, paper, level.T_flange_camera)
    assert len(loc.detections) == 9
    assert loc.surface.planes == ()


def test_timings_get_every_stage_and_change_nothing(level: Scene) -> None:
    timings: dict[str, float] = {}
    timed = localize(level.frame, LocalizationSettings(), level.T_flange_camera, timings=timings)
    plain = localize(level.frame, LocalizationSettings(), level.T_flange_camera)
    stages = {"valid", "surface", "height", "mask", "supports", "split", "border", "shape",
              "extract", "eye2hand"}
    assert set(timings) == stages and all(t >= 0.0 for t in timings.values())
    assert [d.to_detection() for d in timed.detections] == [
        d.to_detection() for d in plain.detections
    ]


@pytest.mark.parametrize("surface", ["plane", "mode"])
def test_localize_is_deterministic(level: Scene, surface: str) -> None:
    s = LocalizationSettings(surface=surface)
    a = localize(level.frame, s, level.T_flange_camera)
    b = localize(level.frame, s, level.T_flange_camera)
    assert a.surface == b.surface
    np.testing.assert_array_equal(a.mask, b.mask)
    np.testing.assert_array_equal(a.height_m, b.height_m)
    assert [d.to_detection() for d in a.detections] == [d.to_detection() for d in b.detections]


def test_pose_checks_accept_and_reject_as_as_T_does(level) -> None:
    """The quick rigidity test in front of ``as_T`` must not change which poses pass."""
    from covillm.geometry.transforms import as_T
    from covillm.perception.localize import _check_T

    nearly = np.eye(4)
    nearly[0, 1] = 3e-6  # inside as_T's tolerance, outside the quick test's
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    assert np.array_equal(_check_T(nearly, "T"), as_T(nearly))
    assert _check_T(np.eye(4), "T") is not None and _check_T(None, "T") is None
    for bad in (mirror, np.ones((4, 4)), np.eye(3), np.full((4, 4), np.nan)):
        with pytest.raises(PerceptionError):
            _check_T(bad, "T")
