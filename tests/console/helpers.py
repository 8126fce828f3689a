"""What the console tests share: a twin session, waiting on its snapshot, the operator's words."""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from covillm.cell.simulated_operator import operator_request
from covillm.config import CellConfig
from covillm.console.hub import Hub
from covillm.console.session import ConsoleSession
from covillm.console.twin import twin_factory
from covillm.perception.detections import read_detections
from covillm.planning.planner import make_planner
from covillm.products import get_product

PRODUCT = get_product(2, 1)  # Case 2: three parts
PARTS = list(PRODUCT.parts)


def twin_session(runs: Path, seed: int = 0) -> ConsoleSession:
    cfg = CellConfig()
    return ConsoleSession(
        Hub(), twin_factory(cfg, PARTS, seed), make_planner("rules", cfg.planner), cfg, runs,
        operator_timeout_s=300,
    )


def end_run(session: ConsoleSession) -> None:
    """E-stop a run a failed test left waiting, so its thread (and GL contexts) end cleanly."""
    if session.running:
        session.estop()
        session.wait(60)


def wait_until(
    pred: Callable[[], Any], timeout: float = 120, what: str = "the condition"
) -> Any:
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        value = pred()
        if value:
            return value
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


def wait_for(session: ConsoleSession, waiting: str, timeout: float = 120) -> dict[str, Any]:
    """The snapshot once the loop waits for ``waiting`` (or fail if the run ends first)."""

    def ready() -> dict[str, Any] | None:
        snap = session.hub.snapshot()
        if snap["waiting"] == waiting:
            return snap
        if snap["finished"] is not None:
            raise AssertionError(f"the run ended before waiting for {waiting}: {snap['finished']}")
        return None

    return wait_until(ready, timeout, f"the loop to wait for {waiting}")


def operator_messages(session: ConsoleSession, seed: int = 0) -> list[str]:
    """The words an operator looking at this run's overlay would type (generated from the twin's
    ground truth, no typos): the first message, then the answers to any questions."""
    assert session.record is not None and session.handle is not None
    detections = read_detections(session.record.folder / "detections.json")
    truth = [(t.name, t.top_center) for t in session.handle.twin.ground_truth()]
    req = operator_request(detections, truth, PARTS, random.Random(seed), typo_rate=0.0)
    return list(req.messages)


def say_until_plan(session: ConsoleSession, messages: list[str]) -> dict[str, Any]:
    """Send the words, answering questions with the later messages; the snapshot at approval."""
    pending = list(messages)
    session.say(pending.pop(0))
    while True:
        snap = wait_until(
            lambda: (s := session.hub.snapshot())["waiting"] in ("approve", "answer") and s,
            120, "a plan or a question",
        )
        if snap["waiting"] == "approve":
            return snap
        assert pending, f"asked {snap['chat'][-1]} with no answer left"
        session.say(pending.pop(0))
