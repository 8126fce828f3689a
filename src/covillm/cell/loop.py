"""The collaborative assembly loop as a small state machine, the same on the twin and the cell.

    scan (camera, scan pose, burst) → localize → words → plan (→ words → plan while the planner
    asks back) → approve → execute (pick, place step i) → check (step i) → execute … → done

Every state ends in the next one or in a terminal one: ``done``, ``stopped`` or ``failed``.
The loop prints nothing and writes no file: it emits typed events
(:mod:`covillm.cell.events`) to its listeners; the run record (:class:`RunRecorder`), the
terminal printer (:class:`ConsolePrinter`) and the web console are listeners.

Faults: any exception in any state, ``BaseException`` included, first calls ``Robot.stop()`` on
the cell's own robot, then closes the run:

- a reported fault (:class:`~covillm.errors.CovillmError`: camera, robot, planner, records) or a
  ``TimeoutError`` → ``stopped``, with the one-line message;
- ``KeyboardInterrupt`` → ``stopped`` ("interrupted by the operator");
- anything else (a bug, ``ValueError`` …) → ``failed``, with ``LoopResult.error`` (one line) and
  the traceback in :class:`~covillm.events.Finished` (the run record keeps it in ``run.json``);
  a ``BaseException`` that is not an ``Exception`` (``SystemExit`` …) is raised again after the
  run is closed.
"""

from __future__ import annotations

import contextlib
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from rich.console import Console

from covillm.camera.base import Camera
from covillm.catalog import Catalog, load_catalog
from covillm.cell import memory_hooks
from covillm.cell.events import (
    TERMINAL,
    Approval,
    Captured,
    Command,
    Event,
    Finished,
    Localized,
    LoopListener,
    Planned,
    PlanReady,
    Said,
    StageDone,
    StageStarted,
    State,
    StateEntered,
    Status,
    StepDone,
)
from covillm.cell.operator import Operator
from covillm.cell.outcome import LoopResult, Progress, StepReport, StopLoop
from covillm.cell.printer import ConsolePrinter
from covillm.cell.probes import EventCamera, EventRobot
from covillm.cell.recorder import RunRecorder, outcome_record
from covillm.cell.records import RunRecord
from covillm.config import CellConfig
from covillm.errors import CovillmError
from covillm.memory.signature import Signature
from covillm.memory.store import ComponentMemory
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain
from covillm.perception.localize import localize
from covillm.planning.plan import Clarify, Plan, PlanStep
from covillm.planning.planner import Planner
from covillm.robot import skills
from covillm.robot.base import Robot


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


class AssemblyLoop:
    """``record`` adds a :class:`RunRecorder`, ``console`` a :class:`ConsolePrinter` (in that
    order, before ``listeners``)."""

    def __init__(
        self,
        cell: Cell,
        planner: Planner,
        operator: Operator,
        config: CellConfig,
        record: RunRecord | None = None,
        console: Console | None = None,
        catalog: Catalog | None = None,
        max_questions: int = 3,
        listeners: Sequence[LoopListener] = (),
        memory: ComponentMemory | None = None,
    ) -> None:
        self.cell = cell
        self.planner = planner
        self.operator = operator
        self.config = config
        self.record = record
        self.catalog = catalog or load_catalog()
        self.max_questions = max_questions
        self.listeners: list[LoopListener] = []
        if record is not None:
            self.listeners.append(RunRecorder(record))
        if console is not None:
            self.listeners.append(ConsolePrinter(console, record.folder if record else None))
        self.listeners.extend(listeners)
        self.robot: Robot = EventRobot(cell.robot, self.emit)
        self.camera: Camera = EventCamera(cell.camera, self.emit)
        self.state: State = State.SCAN
        self.timings: dict[str, float] = {}
        self._p = Progress()
        self.memory = memory  # the memory of components (cell.memory_hooks), if kept
        self.signatures: dict[int, Signature] = {}
        self.memory_taken = False

    def add_listener(self, listener: LoopListener) -> None:
        self.listeners.append(listener)

    def emit(self, event: Event) -> None:
        """Hand ``event`` (stamped with the current state) to every listener, in order."""
        if event.state is None:
            event = replace(event, state=self.state)
        for listener in self.listeners:
            listener.on_event(event)

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time a stage; emit :class:`StageStarted` and :class:`StageDone`."""
        self.emit(StageStarted(stage=name))
        t0 = time.perf_counter()
        try:
            yield
        except BaseException as exc:
            dt = self._add_time(name, t0)
            # keep the fault that ended the stage, even if recording it fails too
            with contextlib.suppress(BaseException):
                self.emit(StageDone(stage=name, duration_s=dt, outcome=_one_line(exc)))
            raise
        self.emit(StageDone(stage=name, duration_s=self._add_time(name, t0)))

    def _add_time(self, name: str, t0: float) -> float:
        dt = time.perf_counter() - t0
        self.timings[name] = self.timings.get(name, 0.0) + dt
        return dt

    # -- states: each does its work and names the next state -----------------------------------
    def _scan(self) -> State:
        with self.stage("camera"):
            self.camera.start()
        with self.stage("scan"):
            skills.go_to_scan_pose(self.robot, self.config)
        with self.stage("capture"):
            T_base_flange = self.robot.flange_pose()
            chain = FilterChain.from_settings(self.config.filters)
            frame = capture(self.camera, chain, self.config.camera.burst, T_base_flange)
            colour = self.camera.read_colour(aligned=True) if self.config.camera.colour else None
            self.emit(Captured(frame=frame, T_base_flange=T_base_flange, colour=colour))
        self._p.frame = frame
        return State.LOCALIZE

    def _localize(self) -> State:
        assert self._p.frame is not None
        with self.stage("localize"):
            extrinsic = self.config.extrinsic.T_flange_camera
            loc = localize(self._p.frame, self.config.localization, extrinsic)
            if self.memory is None:
                self._p.detections = loc.to_file()
            else:  # the file with the memory's suggestions (built once, by annotate)
                self._p.detections, self.signatures = memory_hooks.annotate(
                    self.memory, loc, self.config.localization.top_band_m
                )
            self.emit(Localized(localization=loc, detections=self._p.detections))
        return State.WORDS

    def _words(self) -> State:
        p = self._p
        assert p.detections is not None
        if p.pending_question is None:
            text: str | None = self.operator.words(p.detections)
        else:
            text = self.operator.answer(p.pending_question)
            if text is None:
                raise StopLoop("clarify", f"the plan is not clear: {p.pending_question}")
        assert text is not None
        self.emit(Said(role="operator", text=text))
        if p.messages or p.pending_question is not None:
            p.messages.append(text)
        else:  # the first words: a confirmation of the memory's suggestions becomes naming words
            messages, self.memory_taken = memory_hooks.planner_messages(
                text, p.detections, self.config.planner.trust_memory
            )
            if self.memory_taken:
                self.emit(Said(role="memory", text=messages[0]))
            p.messages.extend(messages)
        return State.PLAN

    def _plan(self) -> State:
        p = self._p
        assert p.detections is not None
        with self.stage("plan"):
            outcome = self.planner.plan(p.detections, p.messages)
        self.emit(Planned(outcome=outcome))
        result = outcome.result
        if isinstance(result, Plan):
            p.plan = result
            self.emit(PlanReady(plan=result))
            return State.APPROVE
        assert isinstance(result, Clarify)
        if len(p.questions) >= self.max_questions:
            raise StopLoop("clarify", f"still unclear after {self.max_questions} questions")
        p.questions.append(result.question)
        p.pending_question = result.question
        self.emit(Said(role="planner", text=result.question))
        return State.WORDS

    def _approve(self) -> State:
        assert self._p.plan is not None
        with self.stage("approve"):
            approved = self.operator.approve(self._p.plan)
        self.emit(Approval(approved=approved))
        if not approved:
            raise StopLoop("rejected", "the operator did not approve the plan; nothing moved")
        return State.EXECUTE if self._p.plan.steps else State.DONE

    def _execute(self) -> State:
        p = self._p
        assert p.plan is not None
        step = p.plan.steps[p.step_index]
        if step.pick_base_m is None:
            raise StopLoop("failed", f"step {step.step}: no base-frame position for the pick")
        part = self.catalog.get(step.component)
        p.step_started = time.perf_counter()
        with self.stage(f"pick {step.step}"):
            skills.pick(self.robot, np.asarray(step.pick_base_m), part, self.config)
        with self.stage(f"place {step.step}"):
            skills.place(self.robot, self.cell.slot_pose(step.target), part, self.config)
        return State.CHECK

    def _check(self) -> State:
        p = self._p
        assert p.plan is not None
        step = p.plan.steps[p.step_index]
        verified: bool | None = None
        if self.cell.verify is not None:
            with self.stage(f"check {step.step}"):
                verified = self.cell.verify(step)
        report = StepReport(
            step.step, step.component, step.detection_id, step.target, verified,
            time.perf_counter() - p.step_started,
        )
        p.reports.append(report)
        self.emit(StepDone(**report.__dict__))
        if verified is False:
            raise StopLoop("failed", f"step {step.step}: {step.component} is not in {step.target}")
        p.step_index += 1
        return State.EXECUTE if p.step_index < len(p.plan.steps) else State.DONE

    # -- the whole loop -------------------------------------------------------------------------
    def run(self) -> LoopResult:
        """Run once from ``scan`` to a terminal state; never raises but for a ``BaseException``
        that is not an ``Exception`` (after stopping the arm and closing the run)."""
        self._p = p = Progress()
        self.timings = {}
        handlers: dict[State, Callable[[], State]] = {
            State.SCAN: self._scan,
            State.LOCALIZE: self._localize,
            State.WORDS: self._words,
            State.PLAN: self._plan,
            State.APPROVE: self._approve,
            State.EXECUTE: self._execute,
            State.CHECK: self._check,
        }
        status: Status = "success"
        message = "every step done"
        failed_in: State | None = None
        error = tb = None
        reraise: BaseException | None = None
        try:
            state = State.SCAN
            while not state.terminal:
                self.state = state
                self.emit(StateEntered(step=self._step_number()))
                state = handlers[state]()
            if self.memory is not None and p.plan is not None:
                run_id = self.record.run_id if self.record is not None else None
                memory_hooks.remember(self.memory, p.plan, self.signatures, run_id)
        except StopLoop as exc:
            status, message = exc.status, str(exc)
            failed_in = self.state if exc.status == "failed" else None
        except BaseException as exc:
            self._safe_stop()
            failed_in, tb = self.state, traceback.format_exc()
            if isinstance(exc, KeyboardInterrupt):
                status, message = "stopped", "interrupted by the operator (Ctrl-C)"
            elif isinstance(exc, CovillmError | TimeoutError):
                status, message = "stopped", _one_line(exc)
            else:
                status, error = "failed", _one_line(exc)
                message = f"unexpected {error} in state {self.state}"
                if not isinstance(exc, Exception):
                    reraise = exc
        finally:
            self._stop_camera()
        self.state = TERMINAL[status]
        total = len(p.plan.steps) if p.plan else 0
        finished = Finished(
            state=self.state, status=status, message=message, steps_done=len(p.reports),
            steps_total=total, timings=dict(self.timings), failed_in=failed_in, error=error,
            traceback=tb,
        )
        listener_errors = []
        for listener in self.listeners:
            try:
                listener.on_event(finished)
            except BaseException as exc:
                listener_errors.append(f"{type(listener).__name__}: {_one_line(exc)}")
        if reraise is not None:
            raise reraise
        return LoopResult(
            status, message, self.record, p.plan, p.reports, dict(self.timings), p.questions,
            self.state, failed_in, error, tb, listener_errors,
        )

    def _step_number(self) -> int | None:
        p = self._p
        if self.state in (State.EXECUTE, State.CHECK) and p.plan is not None:
            return p.plan.steps[p.step_index].step
        return None

    def _safe_stop(self) -> None:
        """``Robot.stop()`` on the cell's robot itself, then (best effort) the record of it."""
        t0 = time.perf_counter()
        stop_error: str | None = None
        try:
            self.cell.robot.stop()
        except BaseException as exc:
            stop_error = f"stop failed: {_one_line(exc)}"
        with contextlib.suppress(BaseException):
            dt = time.perf_counter() - t0
            self.emit(Command(command="stop", error=stop_error, duration_s=dt))

    def _stop_camera(self) -> None:
        try:
            self.camera.stop()
        except BaseException as exc:
            with contextlib.suppress(BaseException):
                self.emit(StageDone(stage="camera stop", duration_s=0.0, outcome=_one_line(exc)))


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


__all__ = ["AssemblyLoop", "Cell", "LoopResult", "StepReport", "StopLoop", "outcome_record"]
