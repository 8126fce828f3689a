"""Every run is kept, crash-safe: a folder per run and an SQLite index of runs.

A run folder holds what is needed to understand or replay it::

    runs/<run_id>/
      run.json            what was asked (product, planner, seed, config, pid) and how it ended;
                          a traceback when an exception ended it
      run.lock            held (``flock``) by the process running it; gone once the run is closed
      events.jsonl        one line per stage: name, state, start, duration, outcome
      depth.png, intrinsics.json, flange_pose.json   the filtered frame the plan was made on
      colour.png          the colour image aligned to depth (when the camera has colour)
      recording.db3       the raw burst (when the camera backend can record)
      detections.json, overlay.png                  localization
      words.jsonl         every operator message and every question asked back
      llm.jsonl           every prompt and raw model reply
      plan.json           the validated plan
      steps.jsonl         each finished step
      commands.jsonl      each robot command with its result

Crash safety: JSON files are replaced atomically (written to a temporary file in the same
folder, ``fsync``-ed, then ``os.replace``-d), so a reader sees the old or the new file, never half
of one; a JSONL line is written and flushed to the kernel per event (a killed process loses
nothing it wrote; at worst a power loss loses the last lines); the index runs in WAL mode. The
running process holds an exclusive ``flock`` on ``run.lock``; the kernel drops it when the
process dies, however it dies. :func:`recover` (called by every :meth:`RunRecord.create` and by
``covillm runs``) marks each "running" run whose lock is free as ``interrupted``, with the steps
its ``steps.jsonl`` shows finished.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import sqlite3
import tempfile
import time
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import IO, Any

from covillm.errors import CovillmError

INDEX_NAME = "index.sqlite"
LOCK_NAME = "run.lock"
RUNNING, INTERRUPTED = "running", "interrupted"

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


class RecordError(CovillmError):
    """A run record could not be written or read."""


def jsonable(value: Any) -> Any:
    """``value`` with arrays, pydantic models, enums, paths and tuples made JSON-able."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json")
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot serialise {type(value).__name__}")


def dumps(value: Any) -> str:
    return json.dumps(jsonable(value))


def write_json_atomic(path: Path, value: Any) -> Path:
    """Write ``value`` as JSON to ``path`` so that ``path`` is always either old or new."""
    text = json.dumps(jsonable(value), indent=2) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The whole lines of a JSONL file; a torn last line (process killed mid-write) is skipped."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text(errors="replace").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return out


@dataclass
class RunRecord:
    """The folder of one run and its row in the index."""

    root: Path
    run_id: str
    kind: str
    started: float = field(default_factory=time.time)
    info: dict[str, Any] = field(default_factory=dict)
    _lock: IO[str] | None = field(default=None, repr=False, compare=False)

    @property
    def folder(self) -> Path:
        return self.root / self.run_id

    @property
    def closed(self) -> bool:
        return self._lock is None

    @classmethod
    def create(cls, root: str | Path, kind: str, **info: Any) -> RunRecord:
        """A new running run; first marks runs of dead processes ``interrupted``."""
        root = Path(root)
        recover(root)
        stamp = time.strftime("%Y%m%d-%H%M%S")
        run = cls(root=root, run_id=f"{stamp}-{uuid.uuid4().hex[:6]}", kind=kind, info=dict(info))
        try:
            run.folder.mkdir(parents=True, exist_ok=False)
            run._lock = _acquire(run.folder / LOCK_NAME)
            if run._lock is None:
                raise RecordError(f"cannot lock the new run {run.folder}")
            owner = {"pid": os.getpid(), "host": socket.gethostname(), "started": run.started}
            run._lock.write(json.dumps(owner) + "\n")
            run._lock.flush()
            run.write_json(
                "run.json",
                {"run_id": run.run_id, "kind": kind, "status": RUNNING, **owner, **info},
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
                        RUNNING,
                        str(run.folder),
                    ),
                )
        except (OSError, sqlite3.Error) as exc:
            raise RecordError(f"cannot create a run under {root}: {exc}") from exc
        return run

    def path(self, name: str) -> Path:
        return self.folder / name

    def write_json(self, name: str, value: Any) -> Path:
        try:
            return write_json_atomic(self.path(name), value)
        except OSError as exc:
            raise RecordError(f"cannot write {self.path(name)}: {exc}") from exc

    def append(self, name: str, value: Any) -> None:
        """One line, flushed before returning."""
        line = dumps(value) + "\n"
        try:
            with self.path(name).open("a") as fh:
                fh.write(line)
        except OSError as exc:
            raise RecordError(f"cannot append to {self.path(name)}: {exc}") from exc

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
        self,
        status: str,
        message: str = "",
        steps_done: int = 0,
        steps_total: int = 0,
        **extra: Any,
    ) -> None:
        """Close the run (``success``, ``failed``, ``stopped``, ``clarify``, ``rejected``):
        ``run.json`` then the index, then the lock is released. ``extra`` goes to ``run.json``."""
        finished = time.time()
        summary = _read_json(self.path("run.json")) or {"run_id": self.run_id, "kind": self.kind}
        summary.update(
            status=status,
            message=message,
            steps_done=steps_done,
            steps_total=steps_total,
            duration_s=finished - self.started,
            **extra,
        )
        self.write_json("run.json", summary)
        try:
            with _index(self.root) as db:
                db.execute(
                    "UPDATE runs SET finished=?, status=?, message=?, steps_done=?, steps_total=?"
                    " WHERE run_id=?",
                    (finished, status, message, steps_done, steps_total, self.run_id),
                )
        except sqlite3.Error as exc:
            raise RecordError(f"cannot update the run index under {self.root}: {exc}") from exc
        self.release()

    def release(self) -> None:
        """Drop the lock (the run is closed, or handed to another process)."""
        lock, self._lock = self._lock, None
        if lock is not None:
            with contextlib.suppress(OSError):
                self.path(LOCK_NAME).unlink()
            lock.close()


def _acquire(path: Path) -> IO[str] | None:
    """An open handle holding an exclusive ``flock`` on ``path``, or ``None`` if another open
    file (of any live process, this one included) holds it."""
    fh = path.open("a+")
    try:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        fh.close()
        return None
    return fh


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        value = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return value if isinstance(value, dict) else None


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _owner_dead(folder: Path) -> bool:
    lock = folder / LOCK_NAME
    if lock.exists():
        held = _acquire(lock)
        if held is None:
            return False
        held.close()
        return True
    summary = _read_json(folder / "run.json") or {}
    pid = summary.get("pid")
    same_host = summary.get("host") in (None, socket.gethostname())
    return not (isinstance(pid, int) and same_host and _pid_alive(pid))


def recover(root: str | Path) -> list[dict[str, Any]]:
    """Mark every ``running`` run whose process is gone as ``interrupted``; return those rows.

    A run is gone when nobody holds its ``run.lock`` (or, for a run without one, when its
    recorded pid is not alive on this host). Its ``steps_done`` is the number of whole lines in
    ``steps.jsonl``, ``steps_total`` the steps of ``plan.json``; the message names the last stage
    ``events.jsonl`` recorded.
    """
    root = Path(root)
    if not (root / INDEX_NAME).exists():
        return []
    try:
        with _index(root) as db:
            db.row_factory = sqlite3.Row
            rows = [dict(r) for r in db.execute("SELECT * FROM runs WHERE status=?", (RUNNING,))]
    except sqlite3.Error as exc:
        raise RecordError(f"cannot read the run index under {root}: {exc}") from exc
    out = []
    for row in rows:
        folder = Path(row["folder"])
        if not _owner_dead(folder):
            continue
        out.append(_mark_interrupted(root, folder, row))
    return out


def _mark_interrupted(root: Path, folder: Path, row: dict[str, Any]) -> dict[str, Any]:
    steps = read_jsonl(folder / "steps.jsonl")
    plan = _read_json(folder / "plan.json") or {}
    events = read_jsonl(folder / "events.jsonl")
    total = len(plan.get("steps", [])) if isinstance(plan.get("steps"), list) else 0
    summary = _read_json(folder / "run.json") or {"run_id": row["run_id"], "kind": row["kind"]}
    last = events[-1].get("stage", "?") if events else "the start"
    message = (
        f"the process (pid {summary.get('pid', '?')}) died after {last}; "
        f"{len(steps)} of {total} steps were done"
    )
    summary.update(
        status=INTERRUPTED,
        message=message,
        steps_done=len(steps),
        steps_total=total,
        recovered_at=time.time(),
    )
    if folder.is_dir():
        write_json_atomic(folder / "run.json", summary)
        with contextlib.suppress(OSError):
            (folder / LOCK_NAME).unlink()
    with _index(root) as db:
        db.execute(
            "UPDATE runs SET status=?, message=?, steps_done=?, steps_total=? WHERE run_id=?",
            (INTERRUPTED, message, len(steps), total, row["run_id"]),
        )
    return {**row, "status": INTERRUPTED, "message": message, "steps_done": len(steps),
            "steps_total": total}


@contextmanager
def _index(root: Path) -> Iterator[sqlite3.Connection]:
    """The index, in WAL mode; any SQLite failure (a corrupt or foreign file) is a
    :class:`RecordError`."""
    root.mkdir(parents=True, exist_ok=True)
    try:
        db = sqlite3.connect(root / INDEX_NAME, timeout=10)
    except sqlite3.Error as exc:
        raise RecordError(f"cannot open the run index {root / INDEX_NAME}: {exc}") from exc
    try:
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
        db.execute(_SCHEMA)
        yield db
        db.commit()
    except sqlite3.Error as exc:
        raise RecordError(f"the run index {root / INDEX_NAME} is unusable: {exc}") from exc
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
