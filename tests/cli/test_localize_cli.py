"""``covillm localize`` through the real entry point: results, and one stderr line per bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from covillm.camera.realsense import connected_serials
from covillm.cli import main
from covillm.geometry.intrinsics import Intrinsics, d435_640x480

COVILLM = Path(sys.executable).parent / "covillm"
INTR = d435_640x480()
BLOCKS = [(100, 120, 50, 40, 30), (300, 260, 36, 36, 20), (470, 100, 70, 30, 45)]


def _scene() -> np.ndarray:
    rng = np.random.default_rng(5)
    z = np.full((480, 640), 400.0)
    for u0, v0, w, h, top in BLOCKS:
        z[v0 : v0 + h, u0 : u0 + w] = 400.0 - top
    return np.round(z + rng.normal(0, 1.0, z.shape)).astype(np.uint16)


@pytest.fixture()
def inputs(tmp_path: Path) -> dict[str, Path]:
    paths = {
        "png": tmp_path / "depth.png",
        "intr": tmp_path / "intr.json",
        "out": tmp_path / "out",
    }
    cv2.imwrite(str(paths["png"]), _scene())
    INTR.to_json(paths["intr"])
    return paths


def run(args: list[str], monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
        ) -> tuple[int, str, str]:
    """Call ``covillm.cli.main`` as the console script does; return (exit code, stdout, stderr)."""
    monkeypatch.setattr(sys, "argv", ["covillm", *args])
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _bad_cases(tmp: Path, inputs: dict[str, Path]) -> list[tuple[list[str], str]]:
    png, intr, out = str(inputs["png"]), str(inputs["intr"]), str(inputs["out"])
    gray8 = tmp / "gray8.png"
    cv2.imwrite(str(gray8), np.full((480, 640), 100, np.uint8))
    colour = tmp / "colour.png"
    cv2.imwrite(str(colour), np.full((480, 640, 3), 100, np.uint8))
    small = tmp / "small.png"
    cv2.imwrite(str(small), np.full((240, 320), 400, np.uint16))
    zeros = tmp / "zeros.png"
    cv2.imwrite(str(zeros), np.zeros((480, 640), np.uint16))
    bad_intr = _write(tmp / "bad_intr.json", json.dumps(
        {"width": 640, "height": 480, "fx": 384, "fy": 384, "ppx": 700, "ppy": 240}))
    partial_intr = _write(tmp / "partial.json", json.dumps({"width": 640, "height": 480}))
    roi = _write(tmp / "roi.toml", "[localization]\nroi_px = [100, 100, 700, 400]\n")
    bad_cfg = _write(tmp / "bad.toml", "[filters]\nspatial_alpha = 7\n")
    sheared = np.eye(4)
    sheared[0, 1] = 0.5
    not_rigid = _write(tmp / "pose1.json", json.dumps(sheared.tolist()))
    keys = _write(tmp / "pose2.json", json.dumps({"xyz": [0, 0, 0.4]}))
    file_out = _write(tmp / "file_out", "x")
    img = ["--image", png, "--intrinsics", intr]
    return [
        (["--image", str(gray8), "--intrinsics", intr, "--out", out], "is 8-bit uint8"),
        (["--image", str(colour), "--intrinsics", intr, "--out", out], "has 3 channels"),
        (["--image", str(small), "--intrinsics", intr, "--out", out],
         "is 320x240 but the intrinsics say 640x480"),
        (["--image", str(zeros), "--intrinsics", intr, "--out", out], "holds no depth"),
        (["--image", str(tmp / "nope.png"), "--intrinsics", intr, "--out", out],
         "depth image not found"),
        (["--image", png, "--out", out], "--image needs --intrinsics"),
        (["--image", png, "--intrinsics", str(bad_intr), "--out", out],
         "principal point (700.0, 240.0) lies outside"),
        (["--image", png, "--intrinsics", str(partial_intr), "--out", out], "fx: Field required"),
        (["--image", png, "--intrinsics", str(tmp / "none.json"), "--out", out],
         "intrinsics file not found"),
        ([*img, "--out", out, "--config", str(roi)],
         "roi_px (100, 100, 700, 400) lies outside the 640x480 frame"),
        ([*img, "--out", out, "--config", str(bad_cfg)], "filters.spatial_alpha"),
        ([*img, "--out", out, "--config", str(tmp / "none.toml")], "config file not found"),
        ([*img, "--out", out, "--flange-pose", str(not_rigid)], "not a proper rotation"),
        ([*img, "--out", out, "--flange-pose", str(keys)], 'expected keys "xyz" and "rpy"'),
        ([*img, "--out", out, "--flange-pose", str(tmp / "none.json")],
         "flange pose file not found"),
        ([*img, "--out", out, "--burst", "0"], "--burst must be at least 1"),
        ([*img, "--out", str(file_out)], "exists and is not a folder"),
        (["--out", out], "no depth input"),
        ([*img, "--recording", str(tmp / "r.db3"), "--out", out], "not both"),
        (["--source", "realsense", "--image", png, "--out", out], "conflicts with --image"),
        (["--recording", str(tmp / "none.db3"), "--out", out], "recording not found"),
        (["--recording", str(tmp / "none.db3"), "--intrinsics", intr, "--out", out],
         "carries its own intrinsics"),
    ]


def test_bad_input_exits_2_with_one_stderr_line(
    tmp_path: Path, inputs: dict[str, Path], monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    for args, message in _bad_cases(tmp_path, inputs):
        code, out, err = run(["localize", *args], monkeypatch, capsys)
        assert code == 2, (args, err)
        assert err.count("\n") == 1 and err.startswith("covillm: error: "), (args, err)
        assert message in err, (args, err)
        assert "Traceback" not in err + out


def test_no_realsense_connected(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    if connected_serials():
        pytest.skip("a RealSense device is connected")
    code, _, err = run(["localize", "--source", "realsense", "--out", str(tmp_path)],
                       monkeypatch, capsys)
    assert code == 2
    assert err == "covillm: error: no RealSense device connected (check the USB 3 cable and " \
                  "udev rules)\n"


def test_console_script_bad_input(inputs: dict[str, Path]) -> None:
    """The installed ``covillm`` script itself: exit 2, one line, no traceback."""
    env = {**os.environ, "COLUMNS": "100"}
    proc = subprocess.run(
        [str(COVILLM), "localize", "--image", str(inputs["png"]), "--out", str(inputs["out"])],
        capture_output=True, text=True, env=env, timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr == "covillm: error: --image needs --intrinsics JSON (width, height, fx, " \
                          "fy, ppx, ppy)\n"


def test_help_teaches_units(monkeypatch: pytest.MonkeyPatch,
                            capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("COLUMNS", "200")
    code, out, _ = run(["localize", "--help"], monkeypatch, capsys)
    assert code == 0
    for phrase in ("metres per depth unit", "in radians", "[camera] burst", "Eye2Hand",
                   "--recording", "realsense", "4x4 matrix"):
        assert phrase in out, phrase


def test_image_to_detections(
    inputs: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("covillm.perception.localize")
    from covillm.perception.detections import read_detections

    pose = _write(tmp_path / "pose.json", json.dumps({"xyz": [0.4, 0.0, 0.45],
                                                       "rpy": [np.pi, 0.0, 0.0]}))
    cell = _write(tmp_path / "cell.toml", "[extrinsic]\ntranslation = [0, 0, 0]\n")
    code, out, err = run(["localize", "--image", str(inputs["png"]), "--intrinsics",
                          str(inputs["intr"]), "--out", str(inputs["out"]), "--burst", "4",
                          "--flange-pose", str(pose), "--config", str(cell)], monkeypatch, capsys)
    assert code == 0, err
    data = read_detections(inputs["out"] / "detections.json")
    assert (inputs["out"] / "overlay.png").is_file()
    assert data.frame.intrinsics == Intrinsics.from_json(inputs["intr"])
    assert data.frame.T_base_flange is not None
    assert "3 parts" in out
    # camera 0.45 m above the table plane z = 0.05, looking straight down (x along +x, y flipped)
    want = []
    for u0, v0, w, h, top in BLOCKS:
        z = (400 - top) / 1000
        u, v = u0 + (w - 1) / 2, v0 + (h - 1) / 2
        want.append((0.4 + (u - INTR.ppx) / INTR.fx * z, -(v - INTR.ppy) / INTR.fy * z,
                     0.05 + top / 1000))
    got = [d.base_m for d in data.detections]
    assert np.allclose(sorted(got), sorted(want), atol=0.003)


def test_recording_gives_the_image_result(
    inputs: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The same frame as a PNG (repeated) or as a 4-frame .db3 yields the same detections file."""
    pytest.importorskip("covillm.perception.localize")
    from covillm.camera.recording import RecordingWriter

    db3 = tmp_path / "scene.db3"
    image = cv2.imread(str(inputs["png"]), cv2.IMREAD_UNCHANGED)
    with RecordingWriter(db3, INTR) as writer:
        for _ in range(4):
            writer.write(image)
    code_a, _, err_a = run(["localize", "--image", str(inputs["png"]), "--intrinsics",
                            str(inputs["intr"]), "--out", str(tmp_path / "a"), "--burst", "4"],
                           monkeypatch, capsys)
    code_b, _, err_b = run(["localize", "--recording", str(db3), "--out", str(tmp_path / "b"),
                                "--burst", "4"], monkeypatch, capsys)
    assert code_a == code_b == 0, err_a + err_b
    a = json.loads((tmp_path / "a" / "detections.json").read_text())
    b = json.loads((tmp_path / "b" / "detections.json").read_text())
    assert a["detections"] == b["detections"] and len(a["detections"]) == 3
    assert a["frame"] == b["frame"]
    code_c, _, err_c = run(["localize", "--recording", str(db3), "--out", str(tmp_path / "c"),
                            "--burst", "5"], monkeypatch, capsys)
    assert code_c == 2
    assert "only 4 of 5 burst frames arrived" in err_c and err_c.count("\n") == 1


def test_recording_with_colour_draws_the_overlay_on_it(
    inputs: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """A .db3 with a colour stream: the overlay is the aligned colour (dimmed), not the height
    map; the same recording without colour keeps the height-map overlay."""
    pytest.importorskip("covillm.perception.localize")
    from covillm.camera.recording import RecordingWriter

    image = cv2.imread(str(inputs["png"]), cv2.IMREAD_UNCHANGED)
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 200, 40, 90  # one colour no turbo map shows
    overlays = {}
    for name, colour in (("rgb", rgb), ("depth", None)):
        db3 = tmp_path / f"{name}.db3"
        with RecordingWriter(db3, INTR, colour_intrinsics=None if colour is None else INTR,
                             T_depth_colour=np.eye(4)) as writer:
            for _ in range(4):
                writer.write(image, colour=colour)
        code, _, err = run(["localize", "--recording", str(db3), "--out", str(tmp_path / name),
                            "--burst", "4"], monkeypatch, capsys)
        assert code == 0, err
        overlays[name] = cv2.imread(str(tmp_path / name / "overlay.png"))
    dimmed = (np.array([90, 40, 200]) * 0.55).astype(np.uint8)  # BGR, outside the parts
    lower = overlays["rgb"][500:]
    assert np.mean(np.all(lower == dimmed, axis=2)) > 0.8
    assert np.mean(np.all(overlays["depth"][500:] == dimmed, axis=2)) == 0.0
