"""``covillm calibrate`` and ``covillm check`` on the twin: recovery, refusals, the pre-flight."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from covillm.calibration.results import board_values, update_toml
from covillm.geometry.transforms import T_from_xyz_rpy, xyz_rpy_from_T


def _covillm(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", "from covillm.cli import main; main()", *args],
                          capture_output=True, text=True, timeout=900)


def test_hand_eye_in_the_twin_recovers_the_mount(tmp_path: Path) -> None:
    r = _covillm("calibrate", "hand-eye", "--twin", "--seed", "7", "--poses", "12",
                 "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    rec = json.loads((tmp_path / "calibration.json").read_text())
    for key in ("T_flange_camera", "T_flange_camera_truth", "T_flange_camera_nominal"):
        assert np.asarray(rec[key]).shape == (4, 4)
    assert rec["nominal_error"]["mm"] > 2.0 or rec["nominal_error"]["deg"] > 1.0
    assert rec["error"]["mm"] < 1.0 and rec["error"]["deg"] < 0.2
    assert {"tsai", "park", "horaud", "andreff", "daniilidis"} <= set(rec["methods"])
    assert (tmp_path / "report.png").stat().st_size > 10_000
    assert "[extrinsic]" in (tmp_path / "cell.toml").read_text()


@pytest.mark.parametrize(("args", "words"), [
    (("--no-target",), "ChArUco board"),
    (("--poses", "3"), "at least 5 poses"),
    (("--max-angle", "0"), "rotate at most"),
])
def test_bad_calibration_input_exits_2_with_one_line(tmp_path: Path, args: tuple[str, ...],
                                                     words: str) -> None:
    r = _covillm("calibrate", "hand-eye", "--twin", "--seed", "1", *args, "--out", str(tmp_path))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in r.stderr
    assert not (tmp_path / "calibration.json").exists()


def test_target_is_written(tmp_path: Path) -> None:
    r = _covillm("calibrate", "target", "--out", str(tmp_path / "charuco.pdf"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "charuco.pdf").read_bytes()[:4] == b"%PDF"


def test_check_fails_with_a_wrong_extrinsic(tmp_path: Path) -> None:
    """The twin (seed 7), its board measured, with its true extrinsic and then 3 mm and 1° off:
    only the second fails the marker check."""
    from covillm.studies.calibration_twin import twin_cell

    with twin_cell(7, target=False) as twin:
        truth = twin.T_flange_camera_truth
        plate = twin.T_base_plate
    wrong = truth @ T_from_xyz_rpy([0.003, 0.0, 0.0], [0.0, np.radians(1.0), 0.0])
    results = {}
    for label, T in (("right", truth), ("wrong", wrong)):
        cfg = tmp_path / f"{label}.toml"
        xyz, rpy = xyz_rpy_from_T(T)
        update_toml(cfg, "extrinsic", {"translation": xyz, "rpy": rpy, "method": "test",
                                       "calibrated_at": "2026-12-01T00:00:00Z",
                                       "residual_mm": 0.1, "residual_deg": 0.01})
        update_toml(cfg, "board", board_values(plate))
        results[label] = _covillm("check", "--config", str(cfg), "--twin", "--seed", "7")
    right, wrong_r = results["right"], results["wrong"]
    ext = [ln for ln in right.stdout.splitlines() if "extrinsic" in ln]
    assert ext and ext[0].startswith("ok"), right.stdout
    assert wrong_r.returncode == 1
    ext = [ln for ln in wrong_r.stdout.splitlines() if "extrinsic" in ln]
    assert ext and ext[0].startswith("FAIL"), wrong_r.stdout
