"""Every run is kept: a folder per run and an SQLite index of runs.

A run folder holds what is needed to understand or replay it::

    runs/<run_id>/
      run.json            what was asked (product, planner, seed, config) and how it ended
      events.jsonl        one line per stage: name, start, duration, outcome
      depth.png, intrinsics.json, flange_pose.json   the filtered frame the plan was made on
      colour.png          the colour image aligned to depth (when the camera has colour)
      recording.db3       the raw burst (when the camera backend can record)
      detections.json, overlay.png                  localization
      words.jsonl         every operator message and every question asked back
      llm.jsonl           every prompt and raw model reply
      plan.json           the validated plan
      commands.jsonl      each robot command with its result

Files are written as the run goes, so a run that fails still leaves all it got to.
"""

from __future__ import annotations

import json
import sqlite3
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

INDEX_NAME = "index.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS runs (
    run_id TEXT PRIMARY KEY,
    started REAL NOT NULL,
    finished REAL,
    kind TEXT NOT NULL,
    product TEXT,
    planner TEXT,
    status TEXT NOT NULL,
    message TEXT,
    steps_done INTEGER DEFAULT 0,
    steps_total INTEGER DEFAULT 0,
    folder TEXT NOT NULL
)
"""


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json")
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot serialise {type(value).__name__}")


def dumps(value: Any) -> str:
    return json.dumps(value, default=_json_default)


@dataclass
class RunRecord:
    """The folder of one run and its row in the index."""

    root: Path
    run_id: str
    kind: str
    started: float = field(default_factory=time.time)
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def folder(self) -> Path:
        return self.root / self.run_id

    @classmethod
    def create(cls, root: str | Path, kind: str, **info: Any) -> RunRecord:
        root = Path(root)
        stamp = time.strftime("%Y%m%d-%H%M%S")
        run = cls(root=root, run_id=f"{stamp}-{uuid.uuid4().hex[:6]}", kind=kind, info=dict(info))
        run.folder.mkdir(parents=True, exist_ok=False)
        run.write_json(
            "run.json", {"run_id": run.run_id, "kind": kind, "status": "running", **info}
        )
        with _index(root) as db:
            db.execute(
                "INSERT INTO runs (run_id, started, kind, product, planner, status, folder)"
                " VALUES (?, ?, ?, ?, ?, ?, ?)",
                (
                    run.run_id,
                    run.started,
                    kind,
                    str(info.get("product", "")),
                    str(info.get("planner", "")),
                    "running",
                    str(run.folder),
                ),
            )
        return run

    def path(self, name: str) -> Path:
        return self.folder / name

    def write_json(self, name: str, value: Any) -> Path:
        p = self.path(name)
        p.write_text(json.dumps(value, indent=2, default=_json_default) + "\n")
        return p

    def append(self, name: str, value: Any) -> None:
        with self.path(name).open("a") as fh:
            fh.write(dumps(value) + "\n")

    def event(self, stage: str, duration_s: float, outcome: str = "ok", **extra: Any) -> None:
        self.append(
            "events.jsonl",
            {
                "stage": stage,
                "t": time.time(),
                "duration_s": duration_s,
                "outcome": outcome,
                **extra,
            },
        )

    def finish(
        self, status: str, message: str = "", steps_done: int = 0, steps_total: int = 0
    ) -> None:
        """Close the run: ``status`` is ``success``, ``failed``, ``stopped`` or ``clarify``."""
        finished = time.time()
        summary = json.loads(self.path("run.json").read_text())
        summary.update(
            status=status,
            message=message,
            steps_done=steps_done,
            steps_total=steps_total,
            duration_s=finished - self.started,
        )
        self.write_json("run.json", summary)
        with _index(self.root) as db:
            db.execute(
                "UPDATE runs SET finished=?, status=?, message=?, steps_done=?, steps_total=?"
                " WHERE run_id=?",
                (finished, status, message, steps_done, steps_total, self.run_id),
            )


@contextmanager
def _index(root: Path) -> Iterator[sqlite3.Connection]:
    root.mkdir(parents=True, exist_ok=True)
    db = sqlite3.connect(root / INDEX_NAME, timeout=10)
    try:
        db.execute(_SCHEMA)
        yield db
        db.commit()
    finally:
        db.close()


def list_runs(root: str | Path, limit: int = 20) -> list[dict[str, Any]]:
    """Most recent runs first, as dictionaries of the index columns."""
    root = Path(root)
    if not (root / INDEX_NAME).exists():
        return []
    with _index(root) as db:
        db.row_factory = sqlite3.Row
        rows = db.execute("SELECT * FROM runs ORDER BY started DESC LIMIT ?", (limit,)).fetchall()
    return [dict(r) for r in rows]
