"""DepthImageCamera: a 16-bit PNG + intrinsics JSON streamed as librealsense frames."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pyrealsense2 as rs
import pytest

from covillm.camera.images import DepthImageCamera, load_depth_png
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain

INTR = Intrinsics(width=80, height=60, fx=48.0, fy=48.0, ppx=40.0, ppy=30.0, depth_scale=0.0001)


def _write(tmp_path: Path, image: np.ndarray, name: str = "depth.png") -> Path:
    path = tmp_path / name
    assert cv2.imwrite(str(path), image)
    return path


def test_png_streams_bit_exact_for_the_burst(tmp_path: Path) -> None:
    image = np.random.default_rng(0).integers(3000, 5000, (60, 80), dtype=np.uint16)
    intr_path = tmp_path / "intr.json"
    INTR.to_json(intr_path)
    with DepthImageCamera(_write(tmp_path, image), intr_path) as cam:
        assert cam.intrinsics == INTR
        frames = [cam.read() for _ in range(3)]
        for frame in frames:
            assert isinstance(frame, rs.depth_frame)
            assert np.array_equal(np.asanyarray(frame.get_data()), image)
        assert frames[0].get_units() == pytest.approx(0.0001)
        assert [f.get_frame_number() for f in frames] == [1, 2, 3]


def test_default_depth_units_are_millimetres(tmp_path: Path) -> None:
    path = tmp_path / "intr.json"
    path.write_text(json.dumps({"width": 80, "height": 60, "fx": 48, "fy": 48, "ppx": 40,
                                "ppy": 30}))
    image = np.full((60, 80), 400, np.uint16)
    with DepthImageCamera(_write(tmp_path, image), path) as cam:
        frame = capture(cam, FilterChain.from_settings(), burst=3)
    assert frame.intrinsics.depth_scale == 0.001
    assert frame.depth_m[30, 40] == pytest.approx(0.400)


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.full((60, 80), 200, np.uint8), "is 8-bit uint8; a depth PNG must be 16-bit"),
        (np.full((60, 80, 3), 200, np.uint16), "has 3 channels"),
        (np.full((60, 80, 3), 200, np.uint8), "has 3 channels"),
        (np.full((30, 40), 200, np.uint16), "is 40x30 but the intrinsics say 80x60"),
        (np.zeros((60, 80), np.uint16), r"holds no depth \(every pixel is 0\)"),
    ],
)
def test_bad_images_are_one_line_input_errors(
    tmp_path: Path, image: np.ndarray, message: str
) -> None:
    with pytest.raises(InputError, match=message) as info:
        load_depth_png(_write(tmp_path, image), INTR)
    assert "\n" not in str(info.value)


def test_missing_and_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="depth image not found"):
        DepthImageCamera(tmp_path / "nope.png", INTR)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not a png")
    with pytest.raises(InputError, match="not a readable image"):
        DepthImageCamera(junk, INTR)
    good = _write(tmp_path, np.ones((60, 80), np.uint16))
    with pytest.raises(InputError, match="intrinsics file not found"):
        DepthImageCamera(good, tmp_path / "missing.json")


def test_real_d435_frame_through_the_chain(shared_dir: Path) -> None:
    """A real D435 tabletop frame: the table is near 452 mm (histogram mode, README)."""
    data = shared_dir / "data" / "realsense"
    camera = DepthImageCamera(data / "tabletop01_depth.png", data / "tabletop01_intrinsics.json")
    with camera as cam:
        frame = capture(cam, FilterChain.from_settings(), burst=4)
    assert frame.depth.shape == (720, 1280)
    valid = frame.depth[frame.depth > 0]
    counts = np.bincount(valid // 4)
    assert 440 <= int(np.argmax(counts)) * 4 <= 465
    raw = cv2.imread(str(data / "tabletop01_depth.png"), cv2.IMREAD_UNCHANGED)
    # hole filling acted
    assert int(np.count_nonzero(frame.depth == 0)) < int(np.count_nonzero(raw == 0))
