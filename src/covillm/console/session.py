"""One console server's runs: a loop per run in a worker thread, the e-stop, history and replay.

The session starts :class:`~covillm.cell.loop.AssemblyLoop` (the same loop as the CLI's) with a
:class:`~covillm.console.operator.WebOperator` and a
:class:`~covillm.console.listener.ConsoleListener`; it holds no loop logic. Only the loop moves the
arm, and only after the operator's Approve. The one robot call the session makes itself is the
e-stop: :meth:`estop` calls ``Robot.stop()`` on the cell's robot at once, from the request's
thread, and then cancels the operator's waits; the loop's next command then fails and the loop
ends the run as ``stopped``, keeping the steps it finished.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from covillm.cell.loop import AssemblyLoop, Cell
from covillm.cell.outcome import LoopResult
from covillm.cell.records import RunRecord, list_runs
from covillm.config import CellConfig
from covillm.console.hub import Hub
from covillm.console.listener import ConsoleListener, View3D
from covillm.console.operator import ConsoleError, WebOperator
from covillm.planning.planner import Planner
from covillm.robot.base import Robot


@dataclass
class CellHandle:
    """A cell ready for one run: the loop's :class:`Cell`, its raw robot (the e-stop's), an
    optional 3D view, what to close afterwards, and what the record keeps about it."""

    cell: Cell
    robot: Robot
    view3d: View3D | None = None
    close: Callable[[], None] = lambda: None
    info: dict[str, Any] = field(default_factory=dict)
    twin: Any = None


CellFactory = Callable[[int], CellHandle]
"""Run number (0, 1, …) → a fresh cell; called in the run's thread."""


class ConsoleSession:
    def __init__(
        self,
        hub: Hub,
        factory: CellFactory,
        planner: Planner,
        config: CellConfig,
        runs: Path,
        kind: str = "console",
        operator_timeout_s: float | None = None,
    ) -> None:
        self.hub = hub
        self.factory = factory
        self.planner = planner
        self.config = config
        self.runs = Path(runs)
        self.kind = kind
        self.operator_timeout_s = operator_timeout_s
        self.runs_started = 0
        self.operator: WebOperator | None = None
        self.handle: CellHandle | None = None
        self.record: RunRecord | None = None
        self.result: LoopResult | None = None
        self.last_stop: dict[str, float] = {}
        self._thread: threading.Thread | None = None
        self._lock = threading.Lock()
        self._ready = threading.Event()

    # -- a run ----------------------------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> str:
        """Start a run (scan → … in the worker thread); its run id."""
        with self._lock:
            if self.running:
                raise ConsoleError("a run is already going; stop it first")
            n = self.runs_started
            self.runs_started += 1
            record = RunRecord.create(self.runs, kind=self.kind, planner=self.planner.name)
            self.record, self.result, self.handle = record, None, None
            self.operator = WebOperator(self.hub, self.operator_timeout_s)
            self._ready.clear()
            self.hub.publish({"kind": "reset", "run_id": record.run_id})
            self._thread = threading.Thread(
                target=self._run, args=(n, record, self.operator), name="covillm-loop", daemon=True
            )
            self._thread.start()
        self._ready.wait(timeout=120)
        return record.run_id

    def _run(self, n: int, record: RunRecord, operator: WebOperator) -> None:
        try:
            handle = self.factory(n)
        except Exception as exc:
            record.finish("failed", f"cannot build the cell: {exc}")
            self.hub.publish({"kind": "finished", "finished": {"status": "failed",
                              "message": f"cannot build the cell: {exc}", "steps_done": 0,
                              "steps_total": 0, "timings": {}}})
            self._ready.set()
            return
        self.handle = handle
        self._ready.set()
        listener = ConsoleListener(self.hub, handle.view3d)
        try:
            loop = AssemblyLoop(
                handle.cell, self.planner, operator, self.config, record, listeners=[listener]
            )
            self.result = loop.run()
        finally:
            handle.close()

    def wait(self, timeout: float | None = None) -> LoopResult | None:
        """Join the run's thread (tests, benches); the result, or None if still going."""
        if self._thread is not None:
            self._thread.join(timeout)
        return None if self.running else self.result

    def _operator(self) -> WebOperator:
        if self.operator is None or not self.running:
            raise ConsoleError("no run is going; press Start first")
        return self.operator

    def say(self, text: str) -> None:
        self._operator().say(text)

    def decide(self, approved: bool) -> None:
        self._operator().decide(approved)

    def estop(self, t_click_ms: float | None = None) -> dict[str, float]:
        """``Robot.stop()`` now, then end every wait of the run. Times (perf_counter, s) of the
        request's arrival ``t_request`` and of the stop's call and return; ``wall_stop_called``
        is the call's Unix time; with the page's click time ``t_click_ms`` (its ``Date.now()``,
        the same machine's clock) also ``click_to_stop_s``."""
        t_request = time.perf_counter()
        handle = self.handle
        out = {"t_request": t_request}
        if handle is not None:
            out["wall_stop_called"] = time.time()
            out["t_stop_called"] = time.perf_counter()
            handle.robot.stop()
            out["t_stop_returned"] = time.perf_counter()
            if t_click_ms is not None:
                out["click_to_stop_s"] = out["wall_stop_called"] - float(t_click_ms) / 1000
        if self.operator is not None:
            self.operator.cancel()
        self.last_stop = out
        self.hub.publish({"kind": "notice", "value": "E-STOP: robot stopped"})
        return out

    # -- history --------------------------------------------------------------------------------
    def history(self, limit: int = 50) -> list[dict[str, Any]]:
        return list_runs(self.runs, limit)

    def folder(self, run_id: str) -> Path:
        if not run_id.replace("-", "").isalnum():
            raise ConsoleError(f"not a run id: {run_id!r}")
        folder = self.runs / run_id
        if not (folder / "run.json").is_file():
            raise ConsoleError(f"no run {run_id}")
        return folder

    def detail(self, run_id: str) -> dict[str, Any]:
        """A run as the history shows it: result, words, plan, steps, timings."""
        folder = self.folder(run_id)

        def read(name: str) -> Any:
            p = folder / name
            try:
                return json.loads(p.read_text()) if p.is_file() else None
            except json.JSONDecodeError:
                return None

        def lines(name: str) -> list[Any]:
            p = folder / name
            if not p.is_file():
                return []
            out = []
            for line in p.read_text().splitlines():
                try:
                    out.append(json.loads(line))
                except json.JSONDecodeError:
                    continue
            return out

        return {
            "run_id": run_id,
            "result": read("run.json"),
            "words": lines("words.jsonl"),
            "plan": read("plan.json"),
            "steps": lines("steps.jsonl"),
            "timings": read("timings.json"),
            "overlay": (folder / "overlay.png").is_file(),
        }

    def replay(self, run_id: str) -> dict[str, Any]:
        """Re-plan a recorded run from its stored burst and words (nothing moves)."""
        from covillm.cell.replay import replay

        r = replay(self.folder(run_id), self.planner, self.config)
        out = {"run_id": run_id, "messages": r.messages, "result": r.outcome.to_json(),
               "same_as_recorded": r.same_plan, "detections": len(r.detections.detections)}
        self.hub.publish({"kind": "notice", "value": f"re-planned {run_id}: "
                          + ("same plan as recorded" if r.same_plan else "a different outcome")})
        return out
