"""The memory store: named signatures in SQLite (``runs/memory.sqlite``, beside the runs index).

A new signature is scored against every remembered name with the calibrated match model of
:mod:`covillm.memory.match` (per-feature spread learned from the name's remembered views, a
pixel-quantization term that grows as the part covers fewer pixels, a χ² acceptance and an
open-set "never named" alternative). Suggestions are unique per scan: names go to detections
highest confidence first, each name and detection at most once, and only at
``min_confidence`` or above.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections import Counter
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from covillm.memory import match
from covillm.memory.errors import ComponentMemoryError
from covillm.memory.signature import Signature

MEMORY_NAME = "memory.sqlite"
MIN_CONFIDENCE = 0.5
"""Below this no name is suggested (a lone name reaches it at the χ² acceptance edge)."""

_SCHEMA = """
CREATE TABLE IF NOT EXISTS components (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL,
    created REAL NOT NULL,
    run_id TEXT,
    signature TEXT NOT NULL
)
"""


@dataclass(frozen=True)
class Entry:
    """One remembered, named signature."""

    id: int
    name: str
    created: float
    run_id: str | None
    signature: Signature


def confidence(a: Signature, b: Signature) -> float:
    """The confidence that ``a`` is the part seen once as ``b`` (a memory of that one view)."""
    return match.confidences(a, match.models([("b", b)]))["b"]


class ComponentMemory:
    """Named signatures in one SQLite file; ``path`` is the file (``runs/memory.sqlite``)."""

    def __init__(self, path: str | Path, min_confidence: float = MIN_CONFIDENCE) -> None:
        self.path = Path(path)
        self.min_confidence = min_confidence
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self._db() as db:
                db.execute(_SCHEMA)
        except (OSError, sqlite3.Error) as exc:
            raise ComponentMemoryError(
                f"cannot open the memory of components {self.path}: {exc}"
            ) from exc

    @classmethod
    def beside(cls, runs_dir: str | Path) -> ComponentMemory:
        """The memory beside a runs index: ``runs_dir/memory.sqlite``."""
        return cls(Path(runs_dir) / MEMORY_NAME)

    @contextmanager
    def _db(self) -> Iterator[sqlite3.Connection]:
        db = sqlite3.connect(self.path)
        try:
            with db:
                yield db
        except sqlite3.Error as exc:
            raise ComponentMemoryError(f"memory of components {self.path}: {exc}") from exc
        finally:
            db.close()

    # -- writing ---------------------------------------------------------------------------
    def remember(self, name: str, sig: Signature, run_id: str | None = None) -> int:
        """Store ``sig`` under ``name``; returns the entry's id."""
        with self._db() as db:
            cur = db.execute(
                "INSERT INTO components (name, created, run_id, signature) VALUES (?, ?, ?, ?)",
                (name, time.time(), run_id, json.dumps(sig.to_dict())),
            )
            return int(cur.lastrowid or 0)

    def forget(self, name: str | None = None) -> int:
        """Remove every entry of ``name`` (all entries when ``None``); how many were removed."""
        with self._db() as db:
            if name is None:
                cur = db.execute("DELETE FROM components")
            else:
                cur = db.execute("DELETE FROM components WHERE name = ?", (name,))
            return int(cur.rowcount)

    # -- reading ---------------------------------------------------------------------------
    def entries(self) -> list[Entry]:
        with self._db() as db:
            rows = db.execute(
                "SELECT id, name, created, run_id, signature FROM components ORDER BY id"
            ).fetchall()
        out = []
        for id_, name, created, run_id, text in rows:
            try:
                sig = Signature.from_dict(json.loads(text))
            except (ValueError, KeyError, TypeError, AssertionError) as exc:
                raise ComponentMemoryError(
                    f"{self.path}: entry {id_} is unreadable: {exc}"
                ) from exc
            out.append(Entry(int(id_), str(name), float(created), run_id, sig))
        return out

    def names(self) -> list[str]:
        return sorted({e.name for e in self.entries()})

    def export(self, path: str | Path) -> Path:
        """Every entry as JSON: ``{"components": [{"id", "name", "created", "run_id",
        "signature"}, ...]}``."""
        path = Path(path)
        data = {
            "components": [
                {"id": e.id, "name": e.name, "created": e.created, "run_id": e.run_id,
                 "signature": e.signature.to_dict()}
                for e in self.entries()
            ]
        }
        try:
            path.write_text(json.dumps(data, indent=2) + "\n")
        except OSError as exc:
            raise ComponentMemoryError(f"cannot write {path}: {exc}") from exc
        return path

    # -- suggesting ------------------------------------------------------------------------
    def scores(self, sig: Signature, entries: Iterable[Entry] | None = None) -> dict[str, float]:
        """Name → confidence that ``sig`` is that part (:func:`.match.confidences`)."""
        es = self.entries() if entries is None else list(entries)
        return match.confidences(sig, match.models((e.name, e.signature) for e in es))

    def suggest(self, sigs: dict[int, Signature], entries: Iterable[Entry] | None = None
                ) -> dict[int, tuple[str, float]]:
        """Detection id → (name, confidence), unique both ways, at ``min_confidence`` or more."""
        es = self.entries() if entries is None else list(entries)
        if not es:
            return {}
        names = match.models((e.name, e.signature) for e in es)
        cands = []
        for det_id, sig in sigs.items():
            for name, c in match.confidences(sig, names).items():
                if c >= self.min_confidence:
                    cands.append((c, det_id, name))
        claims = Counter(name for _, _, name in cands)
        out: dict[int, tuple[str, float]] = {}
        used = {name for name, n in claims.items() if n > 1}  # two look alike: neither
        for c, det_id, name in sorted(cands, key=lambda t: (-t[0], t[1], t[2])):
            if det_id in out or name in used:
                continue
            out[det_id] = (name, c)
            used.add(name)
        return out
