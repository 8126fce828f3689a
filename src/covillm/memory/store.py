"""The memory store: named signatures in SQLite (``runs/memory.sqlite``, beside the runs index).

Matching a new signature ``s`` against a remembered one ``r`` uses per-feature differences scaled
by tolerances ``σ`` (:data:`TOLERANCES`): lengths and the area as log ratios, the height in
metres, circularity, aspect ratio and the first Hu moment as plain differences,

    z_k = Δ_k / σ_k,      confidence = exp(−½ · max_k z_k²)

so one feature far off is enough to rule a name out (a small round pin and a small square pin
agree in size and height, not in circularity). A name's confidence is its best remembered
entry's. Suggestions are unique per scan: names go to detections highest confidence first, each
name and detection at most once, and only at ``min_confidence`` or above.
"""

from __future__ import annotations

import json
import math
import sqlite3
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from covillm.memory.errors import ComponentMemoryError
from covillm.memory.signature import Signature

MEMORY_NAME = "memory.sqlite"
MIN_CONFIDENCE = 0.5
"""Below this no name is suggested."""

TOLERANCES: dict[str, float] = {
    "length": 0.10,  # log ratio
    "width": 0.10,  # log ratio
    "area": 0.20,  # log ratio
    "height": 0.005,  # m
    "circularity": 0.07,
    "aspect": 0.25,
    "hu0": 0.06,
}
"""The ``σ`` of each feature, set before any measurement from the D435's edge noise (about one
pixel, 1 mm at 0.4 m, on a part 8–62 mm across) and never tuned on the reported seeds."""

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


def _z(a: Signature, b: Signature) -> dict[str, float]:
    def log_ratio(x: float, y: float) -> float:
        return math.log(max(x, 1e-9) / max(y, 1e-9))

    t = TOLERANCES
    return {
        "length": log_ratio(a.length_m, b.length_m) / t["length"],
        "width": log_ratio(a.width_m, b.width_m) / t["width"],
        "area": log_ratio(a.area_m2, b.area_m2) / t["area"],
        "height": (a.height_m - b.height_m) / t["height"],
        "circularity": (a.circularity - b.circularity) / t["circularity"],
        "aspect": (a.aspect - b.aspect) / t["aspect"],
        "hu0": (a.hu[0] - b.hu[0]) / t["hu0"],
    }


def confidence(a: Signature, b: Signature) -> float:
    """``exp(−½ · max_k z_k²)`` (see module docs)."""
    worst = max(v * v for v in _z(a, b).values())
    return math.exp(-0.5 * worst)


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
        """Name → confidence that ``sig`` is that part (best entry per name)."""
        out: dict[str, float] = {}
        for e in self.entries() if entries is None else entries:
            c = confidence(sig, e.signature)
            if c > out.get(e.name, -1.0):
                out[e.name] = c
        return out

    def suggest(self, sigs: dict[int, Signature]) -> dict[int, tuple[str, float]]:
        """Detection id → (name, confidence), unique both ways, at ``min_confidence`` or more."""
        entries = self.entries()
        if not entries:
            return {}
        cands = []
        for det_id, sig in sigs.items():
            for name, c in self.scores(sig, entries).items():
                if c >= self.min_confidence:
                    cands.append((c, det_id, name))
        out: dict[int, tuple[str, float]] = {}
        used: set[str] = set()
        for c, det_id, name in sorted(cands, key=lambda t: (-t[0], t[1], t[2])):
            if det_id in out or name in used:
                continue
            out[det_id] = (name, c)
            used.add(name)
        return out
