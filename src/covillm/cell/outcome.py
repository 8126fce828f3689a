"""What one loop run has got to and how it ended: step reports, the result, the stop signal."""

from __future__ import annotations

from dataclasses import dataclass, field

from covillm.camera.base import DepthFrame
from covillm.cell.events import State, Status
from covillm.cell.records import RunRecord
from covillm.errors import CovillmError
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Plan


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
    run: RunRecord | None
    plan: Plan | None = None
    steps: list[StepReport] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    questions: list[str] = field(default_factory=list)
    state: State = State.DONE
    failed_in: State | None = None
    error: str | None = None
    """One line when an exception ended the run (``"ValueError: …"``)."""
    traceback: str | None = None
    listener_errors: list[str] = field(default_factory=list)

    @property
    def steps_done(self) -> int:
        return len(self.steps)


class StopLoop(CovillmError):  # noqa: N818  (a control-flow signal, not an error)
    """Raised inside the loop to end it safely with a status."""

    def __init__(self, status: Status, message: str) -> None:
        super().__init__(message)
        self.status = status


@dataclass
class Progress:
    """What one run has got to so far."""

    frame: DepthFrame | None = None
    detections: DetectionsFile | None = None
    messages: list[str] = field(default_factory=list)
    questions: list[str] = field(default_factory=list)
    pending_question: str | None = None
    plan: Plan | None = None
    step_index: int = 0
    step_started: float = 0.0
    reports: list[StepReport] = field(default_factory=list)
