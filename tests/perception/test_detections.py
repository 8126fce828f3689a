import json
from pathlib import Path

import numpy as np
import pytest

from covillm.errors import InputError
from covillm.geometry.intrinsics import d435_640x480
from covillm.perception.detections import (
    Detection,
    DetectionsFile,
    FrameInfo,
    read_detections,
    write_detections,
)


def _file(with_pose: bool) -> DetectionsFile:
    K = d435_640x480()
    return DetectionsFile(
        frame=FrameInfo(
            intrinsics=K,
            depth_scale=K.depth_scale,
            surface_depth_m=0.4,
            T_base_flange=np.eye(4).tolist() if with_pose else None,
        ),
        detections=[
            Detection(
                id=1,
                pixel=(100.5, 200.0),
                depth_m=0.38,
                area_px=300,
                bbox_px=(20, 20),
                base_m=(0.4, 0.1, 0.02) if with_pose else None,
            )
        ],
    )


@pytest.mark.parametrize("with_pose", [True, False])
def test_round_trip(tmp_path: Path, with_pose: bool) -> None:
    data = _file(with_pose)
    path = write_detections(data, tmp_path / "detections.json")
    assert read_detections(path) == data
    raw = json.loads(path.read_text())
    assert set(raw) == {"frame", "detections"}
    assert set(raw["detections"][0]) == {"id", "pixel", "depth_m", "area_px", "bbox_px", "base_m"}


def test_bad_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not found"):
        read_detections(tmp_path / "x.json")
    p = tmp_path / "d.json"
    p.write_text("[]")
    with pytest.raises(InputError, match="detections file"):
        read_detections(p)
    raw = _file(True).model_dump(mode="json")
    raw["detections"].append(dict(raw["detections"][0]))
    p.write_text(json.dumps(raw))
    with pytest.raises(InputError, match="unique"):
        read_detections(p)
    raw = _file(True).model_dump(mode="json")
    raw["frame"]["T_base_flange"] = [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    p.write_text(json.dumps(raw))
    with pytest.raises(InputError, match="rotation"):
        read_detections(p)


@pytest.mark.parametrize(
    ("field", "value", "says"),
    [("pixel", "[NaN, 200.0]", "pixel"), ("pixel", "[9000.0, 200.0]", "outside the 640x480"),
     ("depth_m", "Infinity", "depth_m"), ("pixel", "[100.0, -1.0]", "outside")],
)
def test_non_finite_numbers_and_pixels_outside_the_frame_are_refused(
    tmp_path: Path, field: str, value: str, says: str
) -> None:
    path = write_detections(_file(False), tmp_path / "d.json")
    data = json.loads(path.read_text())
    text = json.dumps(data)
    key = f'"{field}": ' + json.dumps(data["detections"][0][field])
    assert key in text
    path.write_text(text.replace(key, f'"{field}": {value}', 1))
    with pytest.raises(InputError, match=says):
        read_detections(path)
