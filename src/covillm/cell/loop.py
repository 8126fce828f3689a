"""The collaborative assembly loop, the same on the twin and on the real cell.

    scan pose → capture a burst → localize → base frame → show the numbered overlay
    → operator's words → plan (asking back until clear) → show the plan, wait for approval
    → pick and place step by step → check each step → report

A camera fault, a robot error, a planner failure or Ctrl-C stops the arm, says which steps
finished, and leaves the run folder complete up to that point (see :mod:`covillm.cell.records`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray
from rich.console import Console
from rich.table import Table

from covillm.camera.base import Camera, CameraError
from covillm.catalog import Catalog, load_catalog
from covillm.cell.logged_robot import LoggedRobot
from covillm.cell.operator import Operator
from covillm.cell.recorded_camera import RecordedCamera
from covillm.cell.records import RunRecord
from covillm.config import CellConfig
from covillm.errors import CovillmError
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain
from covillm.perception.detections import DetectionsFile
from covillm.perception.localize import localize, save_localization
from covillm.planning.plan import Clarify, Plan, PlanStep
from covillm.planning.planner import Planner, PlanOutcome
from covillm.robot import skills
from covillm.robot.base import Robot, RobotError

Status = Literal["success", "failed", "stopped", "clarify", "rejected"]


@dataclass
class Cell:
    """What the loop needs of a work cell, twin or real.

    ``slot_pose(name)`` gives ``T_base_slot`` for a catalog slot; ``verify(step)`` checks a finished
    step (the twin asks its physics; the real cell can re-scan or return ``None`` = not checked).
    """

    camera: Camera
    robot: Robot
    slot_pose: Callable[[str], NDArray[np.float64]]
    verify: Callable[[PlanStep], bool | None] | None = None
    name: str = "cell"


@dataclass
class StepReport:
    step: int
    component: str
    detection_id: int
    target: str
    verified: bool | None
    duration_s: float


@dataclass
class LoopResult:
    status: Status
    message: str
    run: RunRecord
    plan: Plan | None = None
    steps: list[StepReport] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    questions: list[str] = field(default_factory=list)

    @property
    def steps_done(self) -> int:
        return len(self.steps)


class StopLoop(CovillmError):  # noqa: N818  (a control-flow signal, not an error)
    """Raised inside the loop to end it safely with a status."""

    def __init__(self, status: Status, message: str) -> None:
        super().__init__(message)
        self.status = status


class AssemblyLoop:
    def __init__(
        self,
        cell: Cell,
        planner: Planner,
        operator: Operator,
        config: CellConfig,
        record: RunRecord,
        console: Console | None = None,
        catalog: Catalog | None = None,
        max_questions: int = 3,
    ) -> None:
        self.cell = cell
        self.robot = LoggedRobot(cell.robot, record)
        self.camera: Camera = RecordedCamera(cell.camera, record.path("recording.db3"))
        self.planner = planner
        self.operator = operator
        self.config = config
        self.record = record
        self.console = console or Console(stderr=True)
        self.catalog = catalog or load_catalog()
        self.max_questions = max_questions
        self.timings: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        outcome = "ok"
        try:
            yield
        except BaseException as exc:
            outcome = f"{type(exc).__name__}: {exc}"
            raise
        finally:
            dt = time.perf_counter() - t0
            self.timings[name] = self.timings.get(name, 0.0) + dt
            self.record.event(name, dt, outcome)
            if outcome == "ok":
                self.console.print(f"[green]✓[/] {name:<10} [dim]{dt * 1000:8.1f} ms[/]")
            else:
                self.console.print(f"[red]✗[/] {name:<10} [dim]{dt * 1000:8.1f} ms[/] {outcome}")

    # -- stages ---------------------------------------------------------------------------------
    def scan_and_localize(self) -> DetectionsFile:
        with self.stage("scan"):
            skills.go_to_scan_pose(self.robot, self.config)
        with self.stage("capture"):
            T_base_flange = self.robot.flange_pose()
            chain = FilterChain.from_settings(self.config.filters)
            frame = capture(self.camera, chain, self.config.camera.burst, T_base_flange)
            cv2.imwrite(str(self.record.path("depth.png")), frame.depth)
            frame.intrinsics.to_json(self.record.path("intrinsics.json"))
            self.record.write_json("flange_pose.json", T_base_flange)
        with self.stage("localize"):
            loc = localize(frame, self.config.localization, self.config.extrinsic.T_flange_camera)
            save_localization(loc, self.record.folder)
            detections = loc.to_file()
        self.console.print(
            f"  {len(detections.detections)} parts localized; overlay: "
            f"{self.record.path('overlay.png')}"
        )
        return detections

    def plan(self, detections: DetectionsFile, questions: list[str]) -> Plan:
        messages = [self.operator.words(detections)]
        self.record.append("words.jsonl", {"role": "operator", "text": messages[0]})
        for _ in range(self.max_questions + 1):
            with self.stage("plan"):
                outcome = self.planner.plan(detections, messages)
            self.record.append("llm.jsonl", outcome_record(outcome))
            result = outcome.result
            if isinstance(result, Plan):
                self.record.write_json("plan.json", result.model_dump(mode="json"))
                return result
            assert isinstance(result, Clarify)
            questions.append(result.question)
            self.record.append("words.jsonl", {"role": "planner", "text": result.question})
            self.console.print(f"[yellow]?[/] {result.question}")
            reply = self.operator.answer(result.question)
            if reply is None:
                raise StopLoop("clarify", f"the plan is not clear: {result.question}")
            self.record.append("words.jsonl", {"role": "operator", "text": reply})
            messages.append(reply)
        raise StopLoop("clarify", f"still unclear after {self.max_questions} questions")

    def show(self, plan: Plan) -> None:
        table = Table(title="Assembly plan", show_lines=False)
        for col in ("step", "part", "detection", "pick (base, mm)", "target slot"):
            table.add_column(col)
        for s in plan.steps:
            pick = (
                "—"
                if s.pick_base_m is None
                else ", ".join(f"{v * 1000:.1f}" for v in s.pick_base_m)
            )
            table.add_row(str(s.step), s.component, f"#{s.detection_id}", pick, s.target)
        self.console.print(table)
        if plan.review:
            self.console.print("[bold]The rules did not understand every word; the planner "
                               "read them as:[/bold]")
            for line in plan.review:
                self.console.print(f"  {line}")

    def execute(self, plan: Plan, reports: list[StepReport]) -> None:
        for step in plan.steps:
            if step.pick_base_m is None:
                raise StopLoop("failed", f"step {step.step}: no base-frame position for the pick")
            part = self.catalog.get(step.component)
            t0 = time.perf_counter()
            with self.stage(f"pick {step.step}"):
                skills.pick(self.robot, np.asarray(step.pick_base_m), part, self.config)
            with self.stage(f"place {step.step}"):
                skills.place(self.robot, self.cell.slot_pose(step.target), part, self.config)
            verified: bool | None = None
            if self.cell.verify is not None:
                with self.stage(f"check {step.step}"):
                    verified = self.cell.verify(step)
            reports.append(
                StepReport(
                    step.step,
                    step.component,
                    step.detection_id,
                    step.target,
                    verified,
                    time.perf_counter() - t0,
                )
            )
            self.record.append("steps.jsonl", reports[-1].__dict__)
            if verified is False:
                raise StopLoop(
                    "failed", f"step {step.step}: {step.component} is not in {step.target}"
                )
            mark = "checked" if verified else "not checked"
            self.console.print(f"  step {step.step}: {step.component} → {step.target} ({mark})")

    # -- the whole loop -------------------------------------------------------------------------
    def run(self) -> LoopResult:
        reports: list[StepReport] = []
        questions: list[str] = []
        plan: Plan | None = None
        status: Status = "success"
        message = "every step done"
        try:
            with self.stage("camera"):
                self.camera.start()
            detections = self.scan_and_localize()
            plan = self.plan(detections, questions)
            self.show(plan)
            with self.stage("approve"):
                approved = self.operator.approve(plan)
            if not approved:
                raise StopLoop("rejected", "the operator did not approve the plan; nothing moved")
            self.execute(plan, reports)
            if any(r.verified is False for r in reports):
                status, message = "failed", "a step failed its check"
        except StopLoop as exc:
            status, message = exc.status, str(exc)
        except (CameraError, RobotError) as exc:
            self._safe_stop()
            status, message = "stopped", f"{type(exc).__name__}: {exc}"
        except CovillmError as exc:
            self._safe_stop()
            status, message = "stopped", str(exc)
        except KeyboardInterrupt:
            self._safe_stop()
            status, message = "stopped", "interrupted by the operator (Ctrl-C)"
        finally:
            try:
                self.camera.stop()
            except CovillmError as exc:
                self.record.event("camera stop", 0.0, f"{type(exc).__name__}: {exc}")
        total = len(plan.steps) if plan else 0
        self.record.write_json("timings.json", self.timings)
        self.record.finish(status, message, steps_done=len(reports), steps_total=total)
        return LoopResult(
            status, message, self.record, plan, reports, dict(self.timings), questions
        )

    def _safe_stop(self) -> None:
        try:
            self.robot.stop()
        except CovillmError as exc:  # already failing: keep the first error, log this one
            self.record.event("stop", 0.0, f"stop failed: {exc}")


def outcome_record(outcome: PlanOutcome) -> dict[str, object]:
    """What of a planner outcome goes to ``llm.jsonl``: every prompt sent and raw reply, the
    validator's findings, the result, and the accounting."""
    return {
        "planner": outcome.planner,
        "exchanges": outcome.exchanges,
        "raw": outcome.raw,
        "findings": [{"code": f.code, "message": f.message} for f in outcome.findings],
        "latency_s": outcome.latency_s,
        "prompt_tokens": outcome.prompt_tokens,
        "completion_tokens": outcome.completion_tokens,
        "attempts": outcome.attempts,
        "result": outcome.result.model_dump(mode="json"),
    }
