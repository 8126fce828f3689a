"""``covillm twin`` writes what `covillm localize` reads; ``covillm study camera-height`` runs."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from covillm.camera.recording import RecordingCamera
from covillm.cli import app
from covillm.cli.localize import read_flange_pose
from covillm.cli.twin import parse_heights, resolve_parts
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics

runner = CliRunner()


def _png(path: Path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image is not None, f"cannot read {path}"
    return image


@pytest.fixture(scope="module")
def scan(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("twin") / "scan"
    result = runner.invoke(
        app, ["twin", "--seed", "4", "--out", str(out), "--parts", "small gear,big round peg"]
    )
    assert result.exit_code == 0, result.output
    return out


def test_twin_writes_the_localize_inputs(scan: Path) -> None:
    depth = _png(scan / "depth.png")
    assert depth.dtype == np.uint16 and depth.shape == (480, 640)
    assert abs(float(np.median(depth[depth > 0])) - 400) <= 2  # 1 unit = 1 mm, table at 0.4 m
    intr = Intrinsics.from_json(scan / "intrinsics.json")
    assert (intr.width, intr.height, intr.depth_scale) == (640, 480, 0.001)
    T = read_flange_pose(scan / "flange_pose.json")
    assert T.shape == (4, 4) and T[2, 2] == pytest.approx(-1.0, abs=1e-3)
    truth = json.loads((scan / "truth.json").read_text())
    assert [p["name"] for p in truth["parts"]] == ["small gear", "big circular pin"]


def test_recording_holds_the_raw_burst(scan: Path) -> None:
    cam = RecordingCamera(scan / "scan.db3")
    with cam:
        frames = [np.asanyarray(cam.read().get_data()).copy() for _ in range(8)]
    last = _png(scan / "depth.png")
    assert np.array_equal(frames[-1], last)
    assert not np.array_equal(frames[0], frames[-1])  # independent sensor noise per frame


def test_localize_on_the_twin_scan_matches_the_truth(scan: Path, tmp_path: Path) -> None:
    out = tmp_path / "loc"
    args = ["localize", "--image", str(scan / "depth.png"), "--intrinsics",
            str(scan / "intrinsics.json"), "--flange-pose", str(scan / "flange_pose.json"),
            "--out", str(out)]  # fmt: skip
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    found = np.array([d["base_m"] for d in json.loads((out / "detections.json").read_text())[
        "detections"]])  # fmt: skip
    truth = json.loads((scan / "truth.json").read_text())["parts"]
    assert len(found) == len(truth)
    for part in truth:
        err = np.min(np.linalg.norm(found - np.asarray(part["top_center_m"]), axis=1))
        assert err <= 0.003, f"{part['name']}: {err * 1000:.2f} mm"


def test_parts_from_table_1_or_names() -> None:
    assert resolve_parts(None, 1, 2) == ["small gear", "medium rectangular pin"]
    assert resolve_parts("large gear, 8x7 pin", None, None) == ["big gear", "small rectangular pin"]
    assert len(resolve_parts(None, None, None)) == 9
    with pytest.raises(InputError, match="go together"):
        resolve_parts(None, 1, None)
    with pytest.raises(InputError, match="unknown part 'spring'"):
        resolve_parts("small gear,spring", None, None)
    with pytest.raises(InputError, match="not both"):
        resolve_parts("small gear", 1, 1)


def test_bad_input_exits_2_with_one_line(tmp_path: Path) -> None:
    exe = Path(sys.executable).with_name("covillm")
    proc = subprocess.run(
        [str(exe), "twin", "--out", str(tmp_path / "x"), "--case", "4", "--product", "1"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "covillm: error: no case 4 in Table 1 (cases: 1, 2, 3)"
    ]


def test_heights_option() -> None:
    assert parse_heights("200:400:100") == [0.2, 0.3, 0.4]
    assert parse_heights("250,700") == [0.25, 0.7]
    with pytest.raises(InputError, match="start:stop:step"):
        parse_heights("200:100:50")


def test_study_writes_csv_and_figure(tmp_path: Path) -> None:
    out = tmp_path / "study"
    result = runner.invoke(
        app,
        ["study", "camera-height", "--out", str(out), "--heights", "300,750",
         "--parts", "big gear,small circular pin"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    rows = list(csv.DictReader((out / "camera_height.csv").open()))
    assert len(rows) == 4
    ok = {(r["part"], float(r["height_mm"])): r["success"] == "True" for r in rows}
    assert ok[("big gear", 300.0)] and ok[("big gear", 750.0)]
    assert ok[("small circular pin", 300.0)]
    assert not ok[("small circular pin", 750.0)]  # an 8 mm pin is too small from 0.75 m
    assert _png(out / "camera_height.png").shape[0] > 100
