"""The same trials as Ray tasks on a local Ray give the serial results (needs the 'ray' extra)."""

from __future__ import annotations

from pathlib import Path

import pytest

from covillm.config import CellConfig
from covillm.studies.sweep import ResultStream, comparable, run_sweep, specs

pytest.importorskip("ray")


@pytest.mark.slow
def test_ray_tasks_give_the_serial_results(tmp_path: Path) -> None:
    todo = specs([(1, 1)], 2, 0, ["rules"], False, tmp_path / "runs", CellConfig())
    settings = {"planners": ["rules"], "execute": False}
    serial = ResultStream(tmp_path / "serial.jsonl", settings)
    on_ray = ResultStream(tmp_path / "ray.jsonl", settings)
    run_sweep(todo, serial)
    results = run_sweep(todo, on_ray, workers=2, ray_address="local")
    assert [r.trial for r in results] == [1, 2]
    assert [comparable(on_ray.done[s.key]) for s in todo] == [
        comparable(serial.done[s.key]) for s in todo]
