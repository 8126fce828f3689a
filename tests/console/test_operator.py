"""The web operator: the loop's waits, ended by the page or by a cancel."""

from __future__ import annotations

import threading
import time

import pytest

from covillm.console.hub import Hub
from covillm.console.operator import ConsoleError, OperatorGone, WebOperator
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Plan

NO_DETECTIONS = DetectionsFile.model_construct(detections=[])


def _wait_for(op: WebOperator, what: str) -> None:
    for _ in range(200):
        if op.waiting == what:
            return
        time.sleep(0.01)
    raise AssertionError(f"never waited for {what}")


def _in_thread(fn):
    out: dict = {}
    t = threading.Thread(target=lambda: out.setdefault("v", fn()))
    t.start()
    return t, out


def test_words_come_from_the_page_and_the_wait_is_shown() -> None:
    hub = Hub()
    op = WebOperator(hub)
    with pytest.raises(ConsoleError, match="not waiting"):
        op.say("too early")
    t, out = _in_thread(lambda: op.words(NO_DETECTIONS))
    _wait_for(op, "words")
    assert hub.snapshot()["waiting"] == "words"
    with pytest.raises(ConsoleError, match="empty"):
        op.say("   ")
    with pytest.raises(ConsoleError, match="approval"):
        op.decide(True)
    op.say("  the  gear first ")
    t.join(2)
    assert out["v"] == "the gear first" and hub.snapshot()["waiting"] is None


def test_approve_waits_for_a_decision_and_a_cancel_ends_every_wait() -> None:
    op = WebOperator(Hub())
    plan = Plan(steps=[])
    t, out = _in_thread(lambda: op.approve(plan))
    _wait_for(op, "approve")
    op.decide(True)
    t.join(2)
    assert out["v"] is True
    with pytest.raises(ConsoleError, match="approval"):
        op.decide(False)  # nothing waits for approval now

    def approve_or_gone() -> object:
        try:
            return op.approve(plan)
        except OperatorGone as exc:
            return exc

    t, out = _in_thread(approve_or_gone)
    _wait_for(op, "approve")
    op.cancel()
    t.join(2)
    assert isinstance(out["v"], OperatorGone)
    for wait in (lambda: op.approve(plan), lambda: op.answer("which?"),
                 lambda: op.words(NO_DETECTIONS)):
        with pytest.raises(OperatorGone):  # cancelled for good
            wait()


def test_a_timeout_ends_the_wait() -> None:
    op = WebOperator(Hub(), timeout_s=0.05)
    with pytest.raises(OperatorGone, match="within"):
        op.words(NO_DETECTIONS)
