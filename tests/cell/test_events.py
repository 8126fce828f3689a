"""The loop's events: order, states, JSON form, and what a listener sees of a run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from covillm.cell.events import (
    Event,
    Finished,
    Localized,
    LoopListener,
    PlanReady,
    StageDone,
    State,
    StateEntered,
    StepDone,
)
from tests.cell.fault_harness import Faults, Scene, build, render_scene


class Collect:
    def __init__(self) -> None:
        self.events: list[Event] = []

    def on_event(self, event: Event) -> None:
        self.events.append(event)


@pytest.fixture(scope="module")
def scene() -> Scene:
    return render_scene()


def test_a_run_seen_by_a_listener(scene: Scene, tmp_path: Path) -> None:
    loop, _, _ = build(scene, tmp_path, Faults(None, "typed"))
    seen = Collect()
    assert isinstance(seen, LoopListener)
    loop.add_listener(seen)
    result = loop.run()
    assert result.status == "success" and result.state is State.DONE
    states = [e.state for e in seen.events if isinstance(e, StateEntered)]
    assert states == [State.SCAN, State.LOCALIZE, State.WORDS, State.PLAN, State.APPROVE,
                      State.EXECUTE, State.CHECK, State.EXECUTE, State.CHECK]
    steps = [e.step for e in seen.events if isinstance(e, StateEntered)]
    assert steps[-4:] == [1, 1, 2, 2]
    assert isinstance(seen.events[-1], Finished) and seen.events[-1].state is State.DONE
    assert sum(isinstance(e, Localized) for e in seen.events) == 1
    assert sum(isinstance(e, PlanReady) for e in seen.events) == 1
    assert [e.step for e in seen.events if isinstance(e, StepDone)] == [1, 2]
    for e in seen.events:  # every event has a JSON form without frames or images
        text = json.dumps(e.to_json())
        assert e.kind in text and len(text) < 20_000
    stages = [e.stage for e in seen.events if isinstance(e, StageDone)]
    assert stages[:5] == ["camera", "scan", "capture", "localize", "plan"]


def test_a_failing_listener_stops_the_arm(scene: Scene, tmp_path: Path) -> None:
    class Broken:
        def on_event(self, event: Event) -> None:
            if isinstance(event, PlanReady):
                raise RuntimeError("console went away")

    loop, robot, _ = build(scene, tmp_path, Faults(None, "typed"))
    loop.add_listener(Broken())
    result = loop.run()
    assert result.status == "failed" and result.failed_in is State.PLAN
    assert result.error == "RuntimeError: console went away"
    names = [c[0] for c in robot.calls]
    assert names[-1] == "stop" and names.count("move_to") == 1  # only the scan pose


def test_an_error_in_a_listener_at_the_end_reaches_the_others(scene: Scene, tmp_path: Path
                                                              ) -> None:
    class BrokenAtEnd:
        def on_event(self, event: Event) -> None:
            if isinstance(event, Finished):
                raise RuntimeError("late")

    loop, _, record = build(scene, tmp_path, Faults(None, "typed"))
    loop.listeners.insert(0, BrokenAtEnd())
    result = loop.run()
    assert result.status == "success"
    assert result.listener_errors == ["BrokenAtEnd: RuntimeError: late"]
    assert json.loads(record.path("run.json").read_text())["status"] == "success"
