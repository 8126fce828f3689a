"""``covillm plan`` through the real entry point: exit codes 0 / 2 / 3 and the JSON shape."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from covillm.catalog import load_catalog
from covillm.perception.detections import write_detections
from covillm.synth.scenes import build_scene

TEXT = ("The leftmost one is the small gear, the one at the top right is a big round pin, the part "
        "below the gear is the small rectangular pin. Assemble the gear first, then the square "
        "pin, then the round pin.")


def covillm(*args: str, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    code = "import sys; from covillm.cli import main; sys.argv = ['covillm', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          input=stdin, timeout=120)


@pytest.fixture(scope="module")
def det(tmp_path_factory: pytest.TempPathFactory) -> Path:
    sc = build_scene([("small gear", 100, 300), ("big circular pin", 520, 90),
                      ("small rectangular pin", 180, 420)], load_catalog())
    return write_detections(sc.detections, tmp_path_factory.mktemp("d") / "detections.json")


def test_plan_json(det: Path) -> None:
    r = covillm("plan", "--detections", str(det), "--say", TEXT, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["status"] == "ok"
    assert [(s["step"], s["component"], s["detection_id"], s["target"]) for s in out["steps"]] == [
        (1, "small gear", 1, "shaft_small"), (2, "small rectangular pin", 3, "rect_8"),
        (3, "big circular pin", 2, "round_16")]
    assert len(out["steps"][0]["pick_base_m"]) == 3


def test_clarify_exits_3_and_interactive_merges_the_answer(det: Path) -> None:
    say = "The leftmost one is the small gear. Assemble the small gear and the big round pin."
    r = covillm("plan", "-d", str(det), "-s", say, "--json")
    assert r.returncode == 3
    out = json.loads(r.stdout)
    assert out["status"] == "clarify" and "big circular pin" in out["question"]
    r2 = covillm("plan", "-d", str(det), "-s", say, "--json", "--interactive", stdin="part 2\n")
    assert r2.returncode == 0, r2.stderr
    assert [s["detection_id"] for s in json.loads(r2.stdout)["steps"]] == [1, 2]
    r3 = covillm("plan", "-d", str(det), "-s", "Part 1 is the small gear.",
                 "-s", "Assemble the small gear.")
    assert r3.returncode == 0 and "shaft_small" in r3.stdout  # the rich table


def test_bad_input_is_one_line_and_exit_2(det: Path, tmp_path: Path) -> None:
    r = covillm("plan", "-d", str(tmp_path / "missing.json"), "-s", TEXT)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "not found" in r.stderr
    bad = tmp_path / "bad.json"
    bad.write_text('{"frame": {}, "detections": []}')
    r = covillm("plan", "-d", str(bad), "-s", TEXT)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    r = covillm("plan", "-d", str(det), "-s", "   ")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    r = covillm("plan", "-d", str(det), "-s", TEXT, "--planner", "nope")
    assert r.returncode == 2 and "unknown planner" in r.stderr
    r = covillm("plan", "-d", str(det))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--say" in r.stderr


def test_no_base_m_gives_null_pick_positions(tmp_path: Path) -> None:
    sc = build_scene([("small gear", 100, 300), ("big circular pin", 520, 90)], load_catalog())
    data = json.loads(sc.detections.model_dump_json())
    for d in data["detections"]:
        del d["base_m"]
    path = tmp_path / "d.json"
    path.write_text(json.dumps(data))
    r = covillm("plan", "-d", str(path), "-s", "Part 2 is the big round pin. Assemble it... "
                "assemble the big round pin.", "--json")
    assert r.returncode == 0, r.stdout + r.stderr
    assert json.loads(r.stdout)["steps"][0]["pick_base_m"] is None
