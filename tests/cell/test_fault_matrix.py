"""Every stage × every fault kind: the arm stops, nothing moves after, the run is closed (or
marked interrupted on the next start) with its finished steps, and nothing recorded is lost.

The harness is :mod:`tests.cell.fault_harness`; ``bench/fault_matrix.py`` prints this
matrix as the table of ``docs/reliability.md``.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cell.fault_harness import (
    KINDS,
    STAGES,
    Scene,
    check,
    render_scene,
    run_in_process,
    run_killed,
)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return render_scene()


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("stage", STAGES)
def test_fault_matrix(scene: Scene, tmp_path: Path, stage: str, kind: str) -> None:
    if kind == "kill":
        cell = run_killed(scene, tmp_path / "runs", stage)
    else:
        cell = run_in_process(scene, tmp_path / "runs", stage, kind)
    assert check(cell) == []


def test_without_faults_the_doubles_assemble(scene: Scene, tmp_path: Path) -> None:
    cell = run_in_process(scene, tmp_path / "runs", None, "typed")
    assert cell.result is not None and cell.result.status == "success", cell.result
    assert cell.result.steps_done == 2 and "stop" not in cell.calls
    assert json.loads((cell.folder / "run.json").read_text())["status"] == "success"


def test_unexpected_exception_stops_the_arm_and_fails_the_run(scene: Scene, tmp_path: Path) -> None:
    cell = run_in_process(scene, tmp_path / "runs", "pick", "unexpected")
    r = cell.result
    assert r is not None and r.status == "failed" and r.error is not None
    assert r.error.startswith("ValueError: injected bug in pick")
    assert cell.fired_at is not None and cell.calls[cell.fired_at:] == ["stop"]
    summary = cell.summary()
    assert summary["status"] == "failed" and summary["failed_in"] == "execute"
    assert "Traceback (most recent call last)" in summary["traceback"]


def test_kill_is_interrupted_on_next_start(scene: Scene, tmp_path: Path) -> None:
    cell = run_killed(scene, tmp_path / "runs", "place")
    summary = cell.summary()
    assert summary["status"] == "interrupted" and summary["steps_done"] == 1
    assert "place 2" in summary["message"] or "pick 2" in summary["message"]
    assert cell.next_start_calls[:3] == ["connect", "stop", "connect"]


def test_a_system_exit_is_raised_again_after_the_run_is_closed(
    scene: Scene, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tests.cell.fault_harness import Faults, build

    faults = Faults("plan", "typed")
    loop, robot, record = build(scene, tmp_path / "runs", faults)

    def exit_now(*args: object) -> None:
        raise SystemExit(4)

    monkeypatch.setattr(loop.planner, "plan", exit_now)
    with pytest.raises(SystemExit):
        loop.run()
    assert [c[0] for c in robot.calls][-1] == "stop"
    assert json.loads(record.path("run.json").read_text())["status"] == "failed"
