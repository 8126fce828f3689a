"""The run record as a loop listener: turns the loop's events into the run folder's files.

See :mod:`covillm.cell.records` for the folder's layout and its crash safety. Each event is written
as it comes, so a run that ends in any way leaves everything it got to.
"""

from __future__ import annotations

from typing import Any

import cv2

from covillm.cell.events import (
    Captured,
    Command,
    Event,
    Finished,
    FrameRead,
    Localized,
    Planned,
    PlanReady,
    Said,
    StageDone,
    StepDone,
)
from covillm.cell.records import RecordError, RunRecord
from covillm.perception.localize import save_localization
from covillm.planning.planner import PlanOutcome


class RunRecorder:
    """Writes one run's folder from its events (a :class:`~covillm.cell.events.LoopListener`)."""

    def __init__(self, record: RunRecord) -> None:
        self.record = record
        self._writer: object | None = None
        self._colour: Any = None
        self.frames_recorded = 0

    def on_event(self, event: Event) -> None:
        r = self.record
        if isinstance(event, StageDone):
            r.event(event.stage, event.duration_s, event.outcome, state=event.state)
        elif isinstance(event, Command):
            entry = {"t": event.t, "command": event.command, "args": list(event.args)}
            if event.error is None:
                entry["result"] = event.result
            else:
                entry["error"] = event.error
            entry["duration_s"] = event.duration_s
            r.append("commands.jsonl", entry)
        elif isinstance(event, FrameRead):
            self._record_frame(event)
        elif isinstance(event, Captured):
            if not cv2.imwrite(str(r.path("depth.png")), event.frame.depth):
                raise RecordError(f"cannot write {r.path('depth.png')}")
            r.write_json("intrinsics.json", event.frame.intrinsics.model_dump())
            r.write_json("flange_pose.json", event.T_base_flange)
            self._colour = None if event.colour is None else event.colour.image
            if self._colour is not None and not cv2.imwrite(str(r.path("colour.png")),
                                                            self._colour[:, :, ::-1]):
                raise RecordError(f"cannot write {r.path('colour.png')}")
        elif isinstance(event, Localized):
            save_localization(event.localization, r.folder, self._colour, event.detections)
        elif isinstance(event, Said):
            r.append("words.jsonl", {"role": event.role, "text": event.text})
        elif isinstance(event, Planned):
            r.append("llm.jsonl", outcome_record(event.outcome))
        elif isinstance(event, PlanReady):
            r.write_json("plan.json", event.plan.model_dump(mode="json"))
        elif isinstance(event, StepDone):
            r.append(
                "steps.jsonl",
                {
                    "step": event.step,
                    "component": event.component,
                    "detection_id": event.detection_id,
                    "target": event.target,
                    "verified": event.verified,
                    "duration_s": event.duration_s,
                },
            )
        elif isinstance(event, Finished):
            self._finish(event)

    def _record_frame(self, event: FrameRead) -> None:
        from covillm.camera.recording import RecordingWriter

        if self._writer is None:
            self._writer = RecordingWriter(self.record.path("recording.db3"), event.intrinsics)
        self._writer.write(event.frame)  # type: ignore[attr-defined]
        self.frames_recorded += 1

    def close_recording(self) -> None:
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.close()  # type: ignore[attr-defined]

    def _finish(self, event: Finished) -> None:
        try:
            self.close_recording()
        finally:
            self.record.write_json("timings.json", event.timings)
            extra: dict[str, object] = {"state": event.state, "failed_in": event.failed_in}
            if event.error is not None:
                extra["error"] = event.error
            if event.traceback is not None:
                extra["traceback"] = event.traceback
            self.record.finish(
                event.status, event.message, event.steps_done, event.steps_total, **extra
            )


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
