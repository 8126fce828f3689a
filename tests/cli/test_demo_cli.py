"""`covillm demo`, `covillm bench` and `covillm replay` through the installed entry point."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

COVILLM = [sys.executable, "-c", "from covillm.cli import main; main()"]


def _run(args: list[str], cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": "egl", "COLUMNS": "120"}
    return subprocess.run(
        COVILLM + args,
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


@pytest.mark.slow
def test_demo_assembles_case1_and_replay_agrees(tmp_path: Path) -> None:
    p = _run(["demo", "--case", "1", "--product", "1", "--seed", "2", "--runs", "runs"], tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "assembled case 1 P1 in order" in p.stdout
    assert "operator:" in p.stdout  # the words the demo plays are shown
    (run,) = list((tmp_path / "runs").glob("2*"))
    assert json.loads((run / "run.json").read_text())["status"] == "success"
    r = _run(["replay", str(run), "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["same_as_recorded"] is True


@pytest.mark.slow
def test_demo_repeat_names_then_only_confirms(tmp_path: Path) -> None:
    p = _run(["demo", "--case", "1", "--product", "1", "--repeat", "2", "--runs", "runs"],
             tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    first, second = sorted((tmp_path / "runs").glob("2*"))
    assert all(d.get("suggestion") is None
               for d in json.loads((first / "detections.json").read_text())["detections"])
    names = {d["suggestion"]["name"]
             for d in json.loads((second / "detections.json").read_text())["detections"]
             if d.get("suggestion")}
    assert names == {"small gear", "small rectangular pin"}  # every part named on run 1
    assert "Yes, as suggested" in p.stdout
    assert "words saved on each repeat" in p.stdout


@pytest.mark.slow
def test_bench_smoke_checks_assembly_from_physics(tmp_path: Path) -> None:
    p = _run(
        [
            "bench",
            "--trials",
            "1",
            "--cases",
            "2",
            "--products",
            "1",
            "--planners",
            "rules",
            "--out",
            "out",
            "--runs",
            "runs",
        ],
        tmp_path,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    summary = json.loads((tmp_path / "out" / "bench.json").read_text())["summary"]
    assert summary["table2"]["rules"]["2"] == [1, 1]
    assert summary["assembly_success"] == 1.0 and summary["detection_recall"] == 1.0
    assert summary["loc_error_mm_max"] <= 3.0
    assert (tmp_path / "out" / "bench.png").stat().st_size > 10_000


def test_demo_bad_case_is_one_line(tmp_path: Path) -> None:
    p = _run(["demo", "--case", "7"], tmp_path)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "no case 7" in p.stderr
    assert "Traceback" not in p.stderr


@pytest.mark.slow
def test_demo_records_the_assembly_as_a_video(tmp_path: Path) -> None:
    p = _run(["demo", "--case", "1", "--seed", "1", "--runs", "runs", "--video", "demo.mp4"],
             tmp_path)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "video: demo.mp4" in p.stdout
    import imageio.v2 as imageio

    frames = imageio.mimread(tmp_path / "demo.mp4", memtest=False)
    assert len(frames) > 20 and frames[0].shape == (360, 480, 3)
    assert not (frames[0] == frames[-1]).all()  # the arm moved, the parts went in


def test_demo_video_needs_mp4_or_gif(tmp_path: Path) -> None:
    p = _run(["demo", "--video", "demo.avi"], tmp_path)
    assert p.returncode == 2 and "--video must end in .mp4 or .gif" in p.stderr
    assert not (tmp_path / "runs").exists()


def test_replay_missing_run_is_one_line(tmp_path: Path) -> None:
    p = _run(["replay", str(tmp_path / "nope")], tmp_path)
    assert p.returncode == 2 and "no run folder" in p.stderr and "Traceback" not in p.stderr
