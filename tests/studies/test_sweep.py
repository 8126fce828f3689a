"""The bench at scale: the same per-trial results serially and in workers; streamed, resumable."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from covillm.config import CellConfig
from covillm.errors import InputError
from covillm.studies.sweep import ResultStream, comparable, run_spec, run_sweep, specs

SETTINGS = {"planners": ["rules"], "execute": False}


def _specs(tmp_path: Path, trials: int = 2) -> list:  # type: ignore[type-arg]
    return specs([(1, 1)], trials, 0, ["rules"], False, tmp_path / "runs", CellConfig())


def test_workers_give_the_serial_results(tmp_path: Path) -> None:
    todo = _specs(tmp_path)
    serial = ResultStream(tmp_path / "serial" / "trials.jsonl", SETTINGS)
    pooled = ResultStream(tmp_path / "pool" / "trials.jsonl", SETTINGS)
    a = run_sweep(todo, serial, workers=1)
    b = run_sweep(todo, pooled, workers=2)
    assert [r.seed for r in a] == [r.seed for r in b] == [s.seed for s in todo]
    assert [comparable(serial.done[s.key]) for s in todo] == [
        comparable(pooled.done[s.key]) for s in todo]
    assert all(r.recall > 0 for r in a)  # the trials really ran the loop
    lines = (tmp_path / "pool" / "trials.jsonl").read_text().splitlines()
    assert json.loads(lines[0]) == {"sweep": SETTINGS} and len(lines) == 3


def test_an_interrupted_sweep_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    todo = _specs(tmp_path, trials=2)
    path = tmp_path / "out" / "trials.jsonl"
    first = ResultStream(path, SETTINGS)
    first.add(todo[0].key, run_spec(todo[0]))  # the sweep died after one trial
    with path.open("a") as fh:
        fh.write('{"key": "c1p1t2s0", "res')  # and mid-line
    ran = []
    again = ResultStream(path, SETTINGS)
    results = run_sweep(todo, again, on_trial=lambda spec, r: ran.append(spec.key))
    assert ran == [todo[1].key] and [r.trial for r in results] == [1, 2]
    with pytest.raises(InputError, match="--fresh"):
        ResultStream(path, {**SETTINGS, "execute": True})
    assert ResultStream(path, {**SETTINGS, "execute": True}, fresh=True).done == {}
