"""The console as a listener of the loop's events (:mod:`covillm.cell.events`).

Each event becomes one or two :class:`~covillm.console.hub.Hub` messages; images are rendered
here, in the loop's thread (MuJoCo's GL contexts belong to the thread that made them): the camera
view on :class:`Captured`, the numbered overlay on :class:`Localized`, and the 3D view of the cell
(``view3d``, a callable the session gives, e.g. a MuJoCo render of the twin) on every robot
command and state change. The listener decides nothing: it only reports.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from covillm.catalog import Catalog, load_catalog
from covillm.cell.events import (
    Approval,
    Captured,
    Command,
    Event,
    Finished,
    Localized,
    Planned,
    PlanReady,
    Said,
    StageStarted,
    StateEntered,
    StepDone,
)
from covillm.console.hub import Hub
from covillm.console.views import depth_view, detections_rows, plan_card, png
from covillm.perception.overlay import render_overlay
from covillm.planning.plan import PlannerReply

View3D = Callable[[], NDArray[np.uint8]]


class ConsoleListener:
    """Hands the loop's events to the pages. ``view3d``: a BGR render of the cell, or None.
    ``min_view_interval_s``: the 3D view is rendered at most this often during motion."""

    def __init__(
        self,
        hub: Hub,
        view3d: View3D | None = None,
        catalog: Catalog | None = None,
        min_view_interval_s: float = 0.25,
    ) -> None:
        self.hub = hub
        self.view3d = view3d
        self.catalog = catalog or load_catalog()
        self.min_view_interval_s = min_view_interval_s
        self.messages: list[str] = []
        self.reply: PlannerReply | None = None
        self._last_view = 0.0
        self.stop_called_at: float | None = None

    def render_view(self, force: bool = False) -> None:
        if self.view3d is None:
            return
        now = time.perf_counter()
        if not force and now - self._last_view < self.min_view_interval_s:
            return
        self._last_view = now
        self.hub.put_image("view3d", png(self.view3d()))

    def on_event(self, event: Event) -> None:
        hub = self.hub
        if isinstance(event, StateEntered):
            hub.publish({"kind": "state", "value": str(event.state), "step": event.step})
            self.render_view(force=True)
        elif isinstance(event, StageStarted):
            hub.publish({"kind": "stage", "value": event.stage})
        elif isinstance(event, Captured):
            frame = event.frame
            hub.put_image("camera", png(depth_view(frame.depth, frame.intrinsics.depth_scale)))
        elif isinstance(event, Localized):
            hub.put_image("overlay", png(render_overlay(event.localization)))
            hub.publish({"kind": "detections", "detections": detections_rows(event.detections)})
        elif isinstance(event, Said):
            if event.role == "operator":
                self.messages.append(event.text)
            hub.publish({"kind": "say", "role": event.role, "text": event.text})
        elif isinstance(event, Planned):
            self.reply = event.outcome.reply
        elif isinstance(event, PlanReady):
            card = plan_card(event.plan, self.reply, self.messages, self.catalog)
            hub.publish({"kind": "plan", "plan": card})
        elif isinstance(event, Approval):
            word = "approved" if event.approved else "rejected"
            hub.publish({"kind": "say", "role": "system", "text": f"plan {word}"})
        elif isinstance(event, Command):
            self.render_view()
        elif isinstance(event, StepDone):
            hub.publish({"kind": "step", "step": _step(event)})
            self.render_view(force=True)
        elif isinstance(event, Finished):
            self.render_view(force=True)
            hub.publish({"kind": "state", "value": str(event.state)})
            hub.publish({"kind": "finished", "finished": _finished(event)})


def _step(e: StepDone) -> dict[str, Any]:
    return {
        "step": e.step,
        "component": e.component,
        "detection_id": e.detection_id,
        "target": e.target,
        "verified": e.verified,
        "duration_s": round(e.duration_s, 3),
    }


def _finished(e: Finished) -> dict[str, Any]:
    return {
        "status": e.status,
        "message": e.message,
        "steps_done": e.steps_done,
        "steps_total": e.steps_total,
        "timings": {k: round(v, 3) for k, v in e.timings.items()},
    }
