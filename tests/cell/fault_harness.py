"""The fault matrix: every stage of a run × every kind of fault, on test doubles.

One twin scene is rendered once (:func:`render_scene`); every cell of the matrix then runs the
real loop (real librealsense filters, real localization, real rules planner, real run record) on
that burst through a software depth device, with a :class:`DoubleRobot` that records the calls it
gets. A :class:`Faults` object fires one fault, once, at one stage:

- ``typed``: the stage's own :class:`~covillm.errors.CovillmError` subclass;
- ``unexpected``: a ``ValueError`` (a bug);
- ``timeout``: ``TimeoutError`` (what a socket or SDK call raises when nothing answers);
- ``interrupt``: ``KeyboardInterrupt``;
- ``kill``: the loop runs in a child process that the parent SIGKILLs at the fault point.

``bench/fault_matrix.py`` runs the whole matrix and prints it as a markdown table
(that is the table in ``docs/reliability.md``).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import random
import signal
import sqlite3
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from covillm.board import slot_pose_base
from covillm.camera.base import CameraError
from covillm.camera.software import SoftwareDepthCamera
from covillm.cell import loop as loop_module
from covillm.cell.events import Event, StageStarted
from covillm.cell.loop import AssemblyLoop, Cell
from covillm.cell.outcome import LoopResult
from covillm.cell.records import RecordError, RunRecord, read_jsonl
from covillm.cell.recovery import recover_and_stop
from covillm.cell.simulated_operator import SimulatedOperator
from covillm.config import CellConfig
from covillm.errors import CovillmError, InputError
from covillm.geometry.intrinsics import Intrinsics
from covillm.perception.detections import DetectionsFile
from covillm.perception.errors import PerceptionError
from covillm.planning.plan import Plan, PlanStep
from covillm.planning.planner import Planner, PlanningError, PlanOutcome, RulesPlanner
from covillm.robot.base import Robot, RobotError

PARTS = ["small gear", "small rectangular pin"]
SEED = 11
STAGES = ("camera", "capture", "localize", "plan", "approve", "pick", "place", "check", "record")
KINDS = ("typed", "unexpected", "timeout", "interrupt", "kill")
TYPED: dict[str, type[CovillmError]] = {
    "camera": CameraError,
    "capture": CameraError,
    "localize": PerceptionError,
    "plan": PlanningError,
    "approve": InputError,
    "pick": RobotError,
    "place": RobotError,
    "check": CameraError,
    "record": RecordError,
}
STEPS_BEFORE = {s: (1 if s in ("pick", "place", "check", "record") else 0) for s in STAGES}
"""Steps finished before the fault: arm faults come on step 2."""
EXPECTED = {"typed": "stopped", "unexpected": "failed", "timeout": "stopped",
            "interrupt": "stopped", "kill": "interrupted"}
MOTION = ("move_to", "set_gripper")


@dataclass
class Scene:
    """One rendered burst and what the doubles need to stand in for the twin."""

    intrinsics: Intrinsics
    images: list[NDArray[np.uint16]]
    T_base_flange: NDArray[np.float64]
    truth: list[tuple[str, tuple[float, float, float]]]


def render_scene(config: CellConfig | None = None) -> Scene:
    """Render the twin's burst at the scan pose once (about a second)."""
    from covillm.robot import skills
    from covillm.twin.cell import TwinCell

    cfg = config or CellConfig()
    with TwinCell(cfg, PARTS, SEED) as twin:
        twin.robot.connect()
        skills.go_to_scan_pose(twin.robot, cfg)
        T = np.asarray(twin.robot.flange_pose(), dtype=float)
        twin.camera.start()
        images = [
            np.asanyarray(twin.camera.read().get_data()).copy() for _ in range(cfg.camera.burst)
        ]
        twin.camera.stop()
        truth = [(t.name, tuple(float(v) for v in t.top_center)) for t in twin.ground_truth()]
        intr = twin.camera.intrinsics
    return Scene(intr, images, T, truth)  # type: ignore[arg-type]


class Faults:
    """Fires one fault of ``kind`` once, when asked at ``stage``; tracks the loop's stage name
    (as a loop listener) so the doubles know when they are in ``pick 2``."""

    def __init__(self, stage: str | None, kind: str, signal_conn: Any = None) -> None:
        self.stage, self.kind, self.conn = stage, kind, signal_conn
        self.current = ""
        self.started: list[str] = []
        self.fired_at: int | None = None
        self.calls_log: list[tuple[str, tuple[Any, ...]]] | None = None

    def on_event(self, event: Event) -> None:
        if isinstance(event, StageStarted):
            self.current = event.stage
            self.started.append(event.stage)

    def maybe(self, stage: str) -> None:
        if stage != self.stage or self.fired_at is not None:
            return
        self.fired_at = len(self.calls_log) if self.calls_log is not None else 0
        if self.kind == "typed":
            raise TYPED[stage](f"injected {stage} fault")
        if self.kind == "unexpected":
            raise ValueError(f"injected bug in {stage}")
        if self.kind == "timeout":
            raise TimeoutError(f"injected: {stage} did not answer in time")
        if self.kind == "interrupt":
            raise KeyboardInterrupt
        if self.kind == "kill":
            self.conn.send(("fired", self.fired_at))
            time.sleep(60)  # the parent SIGKILLs this process now
        raise AssertionError(f"unknown fault kind {self.kind}")


class DoubleRobot(Robot):
    """Records every call; the flange is where it was last sent; closing grips 1 cm of part.
    ``log`` (optional): a JSONL file each call is appended to (survives a SIGKILL)."""

    def __init__(self, T0: NDArray[np.float64], faults: Faults | None = None,
                 log: Path | None = None) -> None:
        self.T = np.asarray(T0, dtype=float).copy()
        self.width = 0.084
        self.calls: list[tuple[str, tuple[Any, ...]]] = []
        self.faults, self.log = faults, log
        self._moves: dict[str, int] = {}
        if faults is not None:
            faults.calls_log = self.calls

    def _record(self, name: str, *args: Any) -> None:
        self.calls.append((name, args))
        if self.log is not None:
            with self.log.open("a") as fh:
                fh.write(json.dumps({"command": name}) + "\n")

    def connect(self) -> None:
        self._record("connect")

    def disconnect(self) -> None:
        self._record("disconnect")

    def flange_pose(self) -> NDArray[np.float64]:
        self._record("flange_pose")
        return self.T.copy()

    def move_to(self, T_base_flange: NDArray[np.float64], speed: float | None = None) -> None:
        f = self.faults
        if f is not None and f.current in ("pick 2", "place 2"):
            n = self._moves[f.current] = self._moves.get(f.current, 0) + 1
            if n == 2:  # the arm is moving within the stage when the fault comes
                f.maybe(f.current.split()[0])
        self._record("move_to", speed)
        self.T = np.asarray(T_base_flange, dtype=float).copy()

    def set_gripper(self, width: float) -> None:
        self._record("set_gripper", width)
        self.width = max(width, 0.01) if width < self.width else width

    def gripper_width(self) -> float:
        self._record("gripper_width")
        return self.width

    def stop(self) -> None:
        self._record("stop")


class FaultyCamera(SoftwareDepthCamera):
    def __init__(self, scene: Scene, faults: Faults) -> None:
        super().__init__(scene.intrinsics, iter(list(scene.images)))
        self.faults = faults

    def start(self) -> None:
        self.faults.maybe("camera")
        super().start()

    def read(self) -> Any:
        if self.frames_read == 3:
            self.faults.maybe("capture")
        return super().read()


class FaultyPlanner(Planner):
    name = "rules"

    def __init__(self, faults: Faults) -> None:
        self.inner, self.faults = RulesPlanner(), faults

    def plan(self, detections: DetectionsFile, messages: Sequence[str]) -> PlanOutcome:
        self.faults.maybe("plan")
        return self.inner.plan(detections, messages)


class FaultyOperator(SimulatedOperator):
    faults: Faults

    def approve(self, plan: Plan) -> bool:
        self.faults.maybe("approve")
        return True


class FaultyRecord(RunRecord):
    faults: Faults | None = None

    def append(self, name: str, value: Any) -> None:
        f = self.faults
        if f is not None and name == "commands.jsonl" and f.current == "pick 2":
            f.maybe("record")
        super().append(name, value)


def faulty_localize(faults: Faults) -> Callable[..., Any]:
    real = loop_module.localize

    def localize(*args: Any, **kwargs: Any) -> Any:
        faults.maybe("localize")
        return real(*args, **kwargs)

    return localize


def build(scene: Scene, runs: Path, faults: Faults, log: Path | None = None
          ) -> tuple[AssemblyLoop, DoubleRobot, FaultyRecord]:
    cfg = CellConfig()
    robot = DoubleRobot(scene.T_base_flange, faults, log)

    def verify(step: PlanStep) -> bool:
        if step.step == 2:
            faults.maybe("check")
        return True

    cell = Cell(camera=FaultyCamera(scene, faults), robot=robot,
                slot_pose=lambda s: slot_pose_base(s, cfg), verify=verify, name="double")
    operator = FaultyOperator(lambda: scene.truth, PARTS, random.Random(SEED))
    operator.faults = faults
    record = FaultyRecord.create(runs, kind="fault", product="case 1 P1")
    record.faults = faults
    loop = AssemblyLoop(cell, FaultyPlanner(faults), operator, cfg, record, listeners=[faults])
    return loop, robot, record


def run_in_process(scene: Scene, runs: Path, stage: str | None, kind: str) -> CellResult:
    faults = Faults(stage, kind)
    loop, robot, record = build(scene, runs, faults)
    saved = loop_module.localize
    loop_module.localize = faulty_localize(faults)  # type: ignore[assignment]
    try:
        result = loop.run()
    finally:
        loop_module.localize = saved  # type: ignore[assignment]
    names = [c[0] for c in robot.calls]
    return CellResult(stage, kind, record.folder, runs, names, faults.fired_at, faults.started,
                      result=result)


def _child(scene: Scene, runs: str, stage: str, log: str, conn: Any) -> None:
    faults = Faults(stage, "kill", conn)
    loop, _, _ = build(scene, Path(runs), faults, Path(log))
    loop_module.localize = faulty_localize(faults)  # type: ignore[assignment]
    loop.run()
    conn.send(("finished", None))


def run_killed(scene: Scene, runs: Path, stage: str) -> CellResult:
    """Run the loop in a fresh child process; SIGKILL it at the fault; recover on "next start"."""
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["tests.cell.fault_harness"])  # children start with it imported
    log = runs / f"calls-{stage}.jsonl"
    runs.mkdir(parents=True, exist_ok=True)
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_child, args=(scene, str(runs), stage, str(log), child))
    proc.start()
    what, fired_at = parent.recv() if parent.poll(60) else ("timeout", None)
    os.kill(proc.pid, signal.SIGKILL)  # type: ignore[arg-type]
    proc.join(10)
    assert what == "fired", f"the child did not reach the {stage} fault ({what})"
    folder = _newest_folder(runs)
    before = read_jsonl(log)
    next_robot = DoubleRobot(scene.T_base_flange)
    recovered = recover_and_stop(runs, next_robot)
    names = [c["command"] for c in before]
    return CellResult(stage, "kill", folder, runs, names, fired_at, [],
                      recovered=recovered, next_start_calls=[c[0] for c in next_robot.calls],
                      exitcode=proc.exitcode)


def _newest_folder(runs: Path) -> Path:
    db = sqlite3.connect(runs / "index.sqlite")
    (folder,) = db.execute("SELECT folder FROM runs ORDER BY started DESC LIMIT 1").fetchone()
    db.close()
    return Path(folder)


@dataclass
class CellResult:
    stage: str | None
    kind: str
    folder: Path
    runs: Path
    calls: list[str]
    fired_at: int | None
    started: list[str]
    result: LoopResult | None = None
    recovered: list[dict[str, Any]] = field(default_factory=list)
    next_start_calls: list[str] = field(default_factory=list)
    exitcode: int | None = None

    def summary(self) -> dict[str, Any]:
        return json.loads((self.folder / "run.json").read_text())


def check(c: CellResult) -> list[str]:
    """Every property the matrix asserts; the failures as sentences (empty: all hold)."""
    bad: list[str] = []
    s = c.summary()
    if c.fired_at is None:
        return [f"the {c.stage} fault never fired"]
    after = c.calls[c.fired_at:]
    if any(name in MOTION for name in after):
        bad.append(f"motion after the fault: {after}")
    if c.kind == "kill":
        if c.exitcode != -signal.SIGKILL:
            bad.append(f"child exit code {c.exitcode}, not SIGKILL")
        if c.next_start_calls[:3] != ["connect", "stop", "connect"]:
            bad.append(f"next start did not stop the arm: {c.next_start_calls}")
        if [r["run_id"] for r in c.recovered] != [s["run_id"]]:
            bad.append("the killed run was not recovered on the next start")
    elif "stop" not in after:
        bad.append("Robot.stop() was not called after the fault")
    if s["status"] != EXPECTED[c.kind]:
        bad.append(f"status {s['status']!r}, expected {EXPECTED[c.kind]!r}")
    db = sqlite3.connect(c.runs / "index.sqlite")
    sql = "SELECT status, steps_done FROM runs WHERE run_id=?"
    row = db.execute(sql, (s["run_id"],)).fetchone()
    db.close()
    if row != (s["status"], s["steps_done"]):
        bad.append(f"index {row} disagrees with run.json")
    if s["steps_done"] != STEPS_BEFORE[str(c.stage)]:
        bad.append(f"steps_done {s['steps_done']}, expected {STEPS_BEFORE[str(c.stage)]}")
    if c.kind == "unexpected" and "ValueError" not in s.get("traceback", ""):
        bad.append("no traceback kept in run.json")
    if (c.folder / "run.lock").exists():
        bad.append("run.lock left behind")
    bad += _nothing_lost(c)
    return bad


def _nothing_lost(c: CellResult) -> list[str]:
    bad = []
    for name in ("commands.jsonl", "events.jsonl", "steps.jsonl", "words.jsonl"):
        p = c.folder / name
        if p.exists():
            lines = p.read_text().splitlines()
            if len(read_jsonl(p)) != len(lines):
                bad.append(f"{name} has a broken line")
    logged = [x["command"] for x in read_jsonl(c.folder / "commands.jsonl")]
    done = c.calls[: c.fired_at]
    lost_one = 1 if c.stage == "record" else 0  # the write that failed
    if logged[: len(done) - lost_one] != done[: len(done) - lost_one]:
        bad.append("commands.jsonl lost robot commands made before the fault")
    stages_ok = [e["stage"] for e in read_jsonl(c.folder / "events.jsonl") if e["outcome"] == "ok"]
    if c.kind != "kill" and stages_ok != c.started[: len(stages_ok)]:
        bad.append("events.jsonl lost stages")
    later = STAGES.index(str(c.stage))
    if later > STAGES.index("localize"):
        json.loads((c.folder / "detections.json").read_text())
    if later > STAGES.index("plan") and len(
            json.loads((c.folder / "plan.json").read_text())["steps"]) != 2:
        bad.append("plan.json lost")
    if len(read_jsonl(c.folder / "steps.jsonl")) != STEPS_BEFORE[str(c.stage)]:
        bad.append("steps.jsonl lost a finished step")
    return bad


def run_matrix(scene: Scene, root: Path) -> dict[tuple[str, str], tuple[str, list[str]]]:
    out = {}
    for stage in STAGES:
        for kind in KINDS:
            runs = root / f"{stage}-{kind}"
            c = run_killed(scene, runs, stage) if kind == "kill" else run_in_process(
                scene, runs, stage, kind)
            out[(stage, kind)] = (c.summary()["status"], check(c))
    return out


def markdown(matrix: dict[tuple[str, str], tuple[str, list[str]]]) -> str:
    lines = ["| stage \\ fault | " + " | ".join(KINDS) + " |",
             "|---|" + "---|" * len(KINDS)]
    for stage in STAGES:
        cells = []
        for kind in KINDS:
            status, bad = matrix[(stage, kind)]
            cells.append(f"{status} ✓" if not bad else f"**{status} ✗** " + "; ".join(bad))
        lines.append(f"| {stage} | " + " | ".join(cells) + " |")
    return "\n".join(lines)

