"""The assembly loop end to end in the twin, with faults injected at each stage."""

from __future__ import annotations

import json
import random
import sqlite3
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pyrealsense2 as rs
import pytest
from numpy.typing import NDArray

from covillm.camera.base import Camera, CameraError
from covillm.cell.loop import AssemblyLoop, Cell
from covillm.cell.operator import ScriptedOperator
from covillm.cell.records import RunRecord, list_runs
from covillm.cell.simulated_operator import SimulatedOperator
from covillm.config import CellConfig
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import PlanStep
from covillm.planning.planner import Planner, PlanningError, PlanOutcome, RulesPlanner
from covillm.robot.base import Robot, RobotError
from covillm.twin.cell import TwinCell
from covillm.twin.success import part_in_slot

PARTS = ["small gear", "small rectangular pin"]
SEED = 11


class FlakyCamera(Camera):
    """Passes frames of a real camera through, then stops delivering after ``n`` frames."""

    def __init__(self, inner: Camera, n: int) -> None:
        self.inner, self.n = inner, n

    def start(self) -> None:
        self.inner.start()

    def stop(self) -> None:
        self.inner.stop()

    @property
    def intrinsics(self) -> Intrinsics:
        return self.inner.intrinsics

    def read(self) -> rs.depth_frame:
        if self.n <= 0:
            raise CameraError("frames stopped arriving (USB unplugged)")
        self.n -= 1
        return self.inner.read()


class FailingRobot(Robot):
    """The twin arm, but once ``armed`` the controller reports an error on the next grasp."""

    def __init__(self, inner: Robot) -> None:
        self.inner, self.armed, self.stopped = inner, False, False

    def connect(self) -> None:
        self.inner.connect()

    def disconnect(self) -> None:
        self.inner.disconnect()

    def flange_pose(self) -> NDArray[np.float64]:
        return self.inner.flange_pose()

    def move_to(self, T_base_flange: NDArray[np.float64], speed: float | None = None) -> None:
        self.inner.move_to(T_base_flange, speed)

    def set_gripper(self, width: float) -> None:
        if self.armed and width < 0.03:
            raise RobotError("xArm error code 1: controller error (C31 collision detected)")
        self.inner.set_gripper(width)

    def gripper_width(self) -> float:
        return self.inner.gripper_width()

    def stop(self) -> None:
        self.stopped = True
        self.inner.stop()


class TimeoutPlanner(Planner):
    name = "timeout"

    def plan(self, detections: DetectionsFile, messages: Sequence[str]) -> PlanOutcome:
        raise PlanningError("LLM did not answer within 30 s (timeout)")


def _loop(
    tmp_path: Path,
    twin: TwinCell,
    planner: Planner | None = None,
    camera: Camera | None = None,
    robot: Robot | None = None,
    operator: object | None = None,
) -> AssemblyLoop:
    twin.robot.connect()
    cell = Cell(
        camera=camera or twin.camera,
        robot=robot or twin.robot,
        slot_pose=twin.scene.slot_pose,
        verify=lambda s: part_in_slot(twin.scene, s.component),
    )
    op = operator or SimulatedOperator(
        lambda: [(t.name, t.top_center) for t in twin.ground_truth()], PARTS, random.Random(SEED)
    )
    record = RunRecord.create(tmp_path / "runs", kind="test", product="case 1 P1")
    return AssemblyLoop(cell, planner or RulesPlanner(), op, CellConfig(), record)  # type: ignore[arg-type]


def _moves(record: RunRecord) -> list[dict[str, object]]:
    path = record.path("commands.jsonl")
    lines = [json.loads(x) for x in path.read_text().splitlines()] if path.exists() else []
    return [x for x in lines if x["command"] == "move_to"]


@pytest.mark.slow
def test_loop_assembles_and_keeps_everything(tmp_path: Path) -> None:
    with TwinCell(CellConfig(), PARTS, SEED) as twin:
        loop = _loop(tmp_path, twin)
        result = loop.run()
        assert result.status == "success", result.message
        assert all(part_in_slot(twin.scene, n) for n in PARTS)  # from the physics
    assert [s.component for s in result.steps] == PARTS
    folder = result.run.folder
    for name in (
        "recording.db3",
        "detections.json",
        "overlay.png",
        "words.jsonl",
        "llm.jsonl",
        "plan.json",
        "commands.jsonl",
        "timings.json",
        "events.jsonl",
        "depth.png",
    ):
        assert (folder / name).exists(), name
    runs = list_runs(tmp_path / "runs")
    assert runs[0]["status"] == "success" and runs[0]["steps_done"] == 2
    db = sqlite3.connect(tmp_path / "runs" / "index.sqlite")
    assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 1


def test_camera_stops_mid_capture(tmp_path: Path) -> None:
    with TwinCell(CellConfig(), PARTS, SEED) as twin:
        loop = _loop(tmp_path, twin, camera=FlakyCamera(twin.camera, 3))
        result = loop.run()
    assert result.status == "stopped"
    assert "3 of 8 burst frames" in result.message
    assert result.steps_done == 0 and result.plan is None
    assert len(_moves(result.run)) == 1  # only the move to the scan pose
    summary = json.loads(result.run.path("run.json").read_text())
    assert summary["status"] == "stopped" and "burst" in summary["message"]


def test_planner_timeout_stops_before_motion(tmp_path: Path) -> None:
    with TwinCell(CellConfig(), PARTS, SEED) as twin:
        result = _loop(tmp_path, twin, planner=TimeoutPlanner()).run()
    assert result.status == "stopped" and "timeout" in result.message
    assert len(_moves(result.run)) == 1
    assert result.run.path("detections.json").exists()  # what was done is kept


def test_words_that_contradict_the_scene_ask_back(tmp_path: Path) -> None:
    words = (
        "The big gear is the leftmost part and the big gear is also the rightmost part. "
        "Assemble the big gear."
    )
    op = ScriptedOperator(words)
    with TwinCell(CellConfig(), PARTS, SEED) as twin:
        result = _loop(tmp_path, twin, operator=op).run()
    assert result.status == "clarify"
    assert op.questions and result.questions == op.questions
    assert len(_moves(result.run)) == 1
    lines = result.run.path("words.jsonl").read_text().splitlines()
    assert json.loads(lines[1])["role"] == "planner"


@pytest.mark.slow
def test_robot_error_on_step_two_stops_safely(tmp_path: Path) -> None:
    with TwinCell(CellConfig(), PARTS, SEED) as twin:
        twin.robot.connect()
        robot = FailingRobot(twin.robot)
        loop = _loop(tmp_path, twin, robot=robot)

        def verify_then_arm(step: PlanStep) -> bool:
            robot.armed = True  # the fault comes during step 2's grasp
            return part_in_slot(twin.scene, step.component)

        loop.cell.verify = verify_then_arm
        result = loop.run()
        assert part_in_slot(twin.scene, PARTS[0])
    assert result.status == "stopped" and "collision" in result.message
    assert result.steps_done == 1 and robot.stopped
    cmds = [json.loads(x) for x in result.run.path("commands.jsonl").read_text().splitlines()]
    assert any("error" in c for c in cmds) and cmds[-1]["command"] == "stop"
    assert json.loads(result.run.path("run.json").read_text())["steps_done"] == 1


def test_operator_rejects_plan_nothing_moves(tmp_path: Path) -> None:
    class Refuser(SimulatedOperator):
        def approve(self, plan: object) -> bool:
            return False

    with TwinCell(CellConfig(), PARTS, SEED) as twin:
        op = Refuser(
            lambda: [(t.name, t.top_center) for t in twin.ground_truth()],
            PARTS,
            random.Random(SEED),
        )
        result = _loop(tmp_path, twin, operator=op).run()
    assert result.status == "rejected" and result.plan is not None
    assert len(_moves(result.run)) == 1


def test_llm_jsonl_keeps_every_prompt_reply_and_finding() -> None:
    from covillm.cell.loop import outcome_record
    from covillm.planning.llm_planner import LLMPlanner
    from tests.planning.test_llm_planner import CATALOG, WORDS, Scripted, scene

    backend = Scripted(["not json at all", '{"status": "ok"}'])
    outcome = LLMPlanner(backend, CATALOG, retries=1).plan(scene(), WORDS)
    entry = json.loads(json.dumps(outcome_record(outcome)))  # must serialise
    assert [e["reply"] for e in entry["exchanges"]] == ["not json at all", '{"status": "ok"}']
    assert entry["exchanges"][1]["messages"][-1]["role"] == "user"  # the findings fed back
    assert entry["findings"] and entry["result"]["status"] == "clarify"


class BuggyRobot(FailingRobot):
    """The twin arm whose driver has a bug: an ordinary ``ValueError`` on step 2's grasp."""

    def set_gripper(self, width: float) -> None:
        if self.armed and width < 0.03:
            raise ValueError("could not convert string to float: 'nan mm'")
        self.inner.set_gripper(width)


@pytest.mark.slow
def test_unexpected_exception_on_step_two_stops_the_arm_and_fails_the_run(tmp_path: Path) -> None:
    with TwinCell(CellConfig(), PARTS, SEED) as twin:
        twin.robot.connect()
        robot = BuggyRobot(twin.robot)
        loop = _loop(tmp_path, twin, robot=robot)

        def verify_then_arm(step: PlanStep) -> bool:
            robot.armed = True
            return part_in_slot(twin.scene, step.component)

        loop.cell.verify = verify_then_arm
        result = loop.run()
    assert robot.stopped and result.status == "failed" and result.steps_done == 1
    assert result.error == "ValueError: could not convert string to float: 'nan mm'"
    [row] = list_runs(tmp_path / "runs")
    assert (row["status"], row["steps_done"]) == ("failed", 1)  # not "running"
    summary = json.loads(result.run.path("run.json").read_text())
    assert "Traceback (most recent call last)" in summary["traceback"]
    cmds = [json.loads(x) for x in result.run.path("commands.jsonl").read_text().splitlines()]
    assert cmds[-1]["command"] == "stop"
    assert not (result.run.folder / "run.lock").exists()


def test_cli_says_one_line_and_exits_2_when_a_run_failed(tmp_path: Path) -> None:
    from covillm.cell.errors import RunFailedError
    from covillm.cell.events import State
    from covillm.cell.outcome import LoopResult
    from covillm.cli.run import exit_on_fault

    run = RunRecord.create(tmp_path, kind="test")
    result = LoopResult("failed", "unexpected", run, state=State.FAILED, failed_in=State.EXECUTE,
                        error="ValueError: boom", traceback="Traceback ...")
    with pytest.raises(RunFailedError) as info:
        exit_on_fault(result)
    assert "\n" not in str(info.value) and "execute: ValueError: boom" in str(info.value)
    exit_on_fault(LoopResult("stopped", "Ctrl-C", run))  # a stop is not a fault of ours
