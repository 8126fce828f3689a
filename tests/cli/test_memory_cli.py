"""``covillm memory list|forget|export`` and strict detections files, through the entry point."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from covillm.catalog import load_catalog
from covillm.memory.signature import Signature
from covillm.memory.store import ComponentMemory
from covillm.perception.detections import write_detections
from covillm.synth.scenes import build_scene

SIG = Signature(3.3e-4, 0.022, 0.022, 0.020, 0.93, 1.0, (0.85, 3.0, 5, 5, 10, 7, 10))


def covillm(*args: str) -> subprocess.CompletedProcess[str]:
    code = "import sys; from covillm.cli import main; sys.argv = ['covillm', *sys.argv[1:]]; main()"
    env = {**os.environ, "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=120, env=env)


def test_list_forget_export(tmp_path: Path) -> None:
    ComponentMemory.beside(tmp_path).remember("small gear", SIG, "run-1")
    r = covillm("memory", "list", "--runs", str(tmp_path))
    assert r.returncode == 0 and "small gear" in r.stdout
    out = tmp_path / "memory.json"
    assert covillm("memory", "export", str(out), "--runs", str(tmp_path)).returncode == 0
    assert json.loads(out.read_text())["components"][0]["name"] == "small gear"
    bad = covillm("memory", "forget", "big gear", "--runs", str(tmp_path))
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "no remembered" in bad.stderr
    assert covillm("memory", "forget", "small gear", "--runs", str(tmp_path)).returncode == 0
    assert ComponentMemory.beside(tmp_path).entries() == []
    assert covillm("memory", "--help").returncode == 0


def test_plan_refuses_a_pixel_outside_the_frame(tmp_path: Path) -> None:
    sc = build_scene([("small gear", 100, 300), ("big circular pin", 520, 90)], load_catalog())
    path = write_detections(sc.detections, tmp_path / "detections.json")
    data = json.loads(path.read_text())
    data["detections"][0]["pixel"] = [9000.0, 300.0]
    path.write_text(json.dumps(data))
    r = covillm("plan", "--detections", str(path), "--say", "part 1 is the small gear, go")
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "outside the 640x480 frame" in r.stderr
    data["detections"][0]["pixel"] = [float("nan"), 300.0]
    path.write_text(json.dumps(data))  # json writes NaN, as a careless tool would
    r = covillm("plan", "--detections", str(path), "--say", "part 1 is the small gear, go")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
