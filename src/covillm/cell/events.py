"""What the assembly loop tells its listeners: its states, and one typed event per happening.

The loop (:mod:`covillm.cell.loop`) prints nothing and writes no file. It moves through

    scan → localize → words → plan → approve → execute → check → (execute → check …) → done
                                                            any state → stopped | failed

and hands every happening, as one of the event classes below, to each listener in the order the
listeners were given. A listener is anything with ``on_event(event)``
(:class:`LoopListener`); the CLI printer (:mod:`covillm.cell.printer`), the run record
(:mod:`covillm.cell.recorder`) and the web console are listeners.

The contract, kept stable for listeners written elsewhere:

- events are frozen dataclasses; dispatch on the class (``isinstance``) or on ``event.kind``;
- every event has ``state`` (the loop's state when it happened) and ``t`` (Unix time, s);
- :class:`Finished` is the last event of every run, whatever happened, and comes after the arm
  was stopped when a fault ended the run;
- ``event.to_json()`` is a JSON-able dict of the light fields (never frames or images), for
  consoles and logs;
- a listener that raises during the run is a fault like any other: the arm stops and the run ends
  (``stopped`` for a :class:`~covillm.errors.CovillmError`, else ``failed``). An exception from a
  listener while :class:`Finished` is handed out is kept in ``LoopResult.listener_errors`` and
  the other listeners still get the event.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from enum import StrEnum
from typing import TYPE_CHECKING, Any, ClassVar, Literal, Protocol, runtime_checkable

if TYPE_CHECKING:
    import pyrealsense2 as rs

    from covillm.camera.base import DepthFrame
    from covillm.geometry.intrinsics import Intrinsics
    from covillm.perception.detections import DetectionsFile
    from covillm.perception.localize import Localization
    from covillm.planning.plan import Plan
    from covillm.planning.planner import PlanOutcome


class State(StrEnum):
    """The loop's states; the last three are terminal."""

    SCAN = "scan"
    LOCALIZE = "localize"
    WORDS = "words"
    PLAN = "plan"
    APPROVE = "approve"
    EXECUTE = "execute"
    CHECK = "check"
    DONE = "done"
    STOPPED = "stopped"
    FAILED = "failed"

    @property
    def terminal(self) -> bool:
        return self in (State.DONE, State.STOPPED, State.FAILED)


Status = Literal["success", "failed", "stopped", "clarify", "rejected"]
"""How a run ended: ``success`` (every step done and checked or not checkable), ``failed`` (a
step failed its check, or an unexpected exception), ``stopped`` (a reported fault: camera, robot,
planner, timeout, Ctrl-C), ``clarify`` (the plan stayed unclear), ``rejected`` (not approved)."""

TERMINAL: dict[str, State] = {
    "success": State.DONE,
    "failed": State.FAILED,
    "stopped": State.STOPPED,
    "clarify": State.STOPPED,
    "rejected": State.STOPPED,
}
"""The terminal state each status ends in."""

_HEAVY = frozenset({"frame", "raw", "localization", "outcome", "intrinsics"})


@dataclass(frozen=True, kw_only=True)
class Event:
    """Base of every loop event."""

    kind: ClassVar[str] = "event"
    state: State | None = None
    """The loop's state when this happened (filled in by the loop)."""
    t: float = field(default_factory=time.time)

    def to_json(self) -> dict[str, Any]:
        """The light fields as JSON-able values (frames, images and raw outcomes left out)."""
        from covillm.cell.records import jsonable

        out: dict[str, Any] = {"kind": self.kind}
        for f in fields(self):
            if f.name not in _HEAVY:
                out[f.name] = jsonable(getattr(self, f.name))
        return out


@dataclass(frozen=True, kw_only=True)
class StateEntered(Event):
    """The loop entered ``state``; ``step`` is the plan step for ``execute`` and ``check``."""

    kind: ClassVar[str] = "state"
    step: int | None = None


@dataclass(frozen=True, kw_only=True)
class StageStarted(Event):
    """A timed stage began: ``camera``, ``scan``, ``capture``, ``localize``, ``plan``,
    ``approve``, ``pick N``, ``place N``, ``check N``."""

    kind: ClassVar[str] = "stage_started"
    stage: str


@dataclass(frozen=True, kw_only=True)
class StageDone(Event):
    """A timed stage ended, ``outcome`` ``"ok"`` or ``"ErrorType: message"``."""

    kind: ClassVar[str] = "stage"
    stage: str
    duration_s: float
    outcome: str = "ok"


@dataclass(frozen=True, kw_only=True)
class FrameRead(Event):
    """A raw depth frame the camera delivered (the record keeps the burst as ``.db3``)."""

    kind: ClassVar[str] = "frame"
    frame: rs.depth_frame
    index: int
    intrinsics: Intrinsics


@dataclass(frozen=True, kw_only=True)
class Captured(Event):
    """The filtered frame of the burst, taken at flange pose ``T_base_flange`` (4x4, m), and the
    colour image aligned to it when the camera has colour (``colour``: a ColourFrame or None)."""

    kind: ClassVar[str] = "captured"
    frame: DepthFrame
    T_base_flange: Any
    colour: Any = None


@dataclass(frozen=True, kw_only=True)
class Localized(Event):
    """Algorithm 1's result; ``detections`` are what the overlay numbers."""

    kind: ClassVar[str] = "localized"
    localization: Localization
    detections: DetectionsFile

    @property
    def count(self) -> int:
        return len(self.detections.detections)


@dataclass(frozen=True, kw_only=True)
class Said(Event):
    """A message of the dialogue: the operator's words or answers, the planner's questions."""

    kind: ClassVar[str] = "said"
    role: Literal["operator", "planner", "memory"]
    text: str


@dataclass(frozen=True, kw_only=True)
class Planned(Event):
    """One planner call: every prompt and raw reply, findings, result and accounting."""

    kind: ClassVar[str] = "planned"
    outcome: PlanOutcome


@dataclass(frozen=True, kw_only=True)
class PlanReady(Event):
    """The validated plan, shown before approval."""

    kind: ClassVar[str] = "plan"
    plan: Plan


@dataclass(frozen=True, kw_only=True)
class Approval(Event):
    kind: ClassVar[str] = "approval"
    approved: bool


@dataclass(frozen=True, kw_only=True)
class Command(Event):
    """One robot command (SI units) and its result or error, after it returned."""

    kind: ClassVar[str] = "command"
    command: str
    args: tuple[Any, ...] = ()
    result: Any = None
    error: str | None = None
    duration_s: float = 0.0


@dataclass(frozen=True, kw_only=True)
class StepDone(Event):
    """A plan step finished: picked, placed and checked (``verified`` ``None``: not checkable)."""

    kind: ClassVar[str] = "step"
    step: int
    component: str
    detection_id: int
    target: str
    verified: bool | None
    duration_s: float


@dataclass(frozen=True, kw_only=True)
class Finished(Event):
    """The run ended (always the last event). ``state`` is the terminal state; ``failed_in`` the
    state the fault came in; ``error`` one line and ``traceback`` the full text for exceptions."""

    kind: ClassVar[str] = "finished"
    status: Status
    message: str
    steps_done: int
    steps_total: int
    timings: dict[str, float] = field(default_factory=dict)
    failed_in: State | None = None
    error: str | None = None
    traceback: str | None = None


@runtime_checkable
class LoopListener(Protocol):
    """Anything the loop hands its events to."""

    def on_event(self, event: Event) -> None:
        """Called once per event, in the loop's thread, in order."""


__all__ = [
    "TERMINAL",
    "Approval",
    "Captured",
    "Command",
    "Event",
    "Finished",
    "FrameRead",
    "Localized",
    "LoopListener",
    "PlanReady",
    "Planned",
    "Said",
    "StageDone",
    "StageStarted",
    "State",
    "StateEntered",
    "Status",
    "StepDone",
]
