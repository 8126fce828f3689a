"""Table 2 trials at scale: serial, in a process pool, or as Ray tasks, streamed to disk.

Every backend runs the very same function, :func:`run_spec`, on a :class:`TrialSpec` (plain,
picklable data: case, product, trial, base seed, planner names, config). Its result depends only
on the spec (the trial's seed fixes layout, sensor noise and words), so a trial gives the same
:class:`~covillm.studies.table2.TrialResult` serially, in a worker or on a Ray node; only
wall-clock timings differ.

Results stream to ``trials.jsonl`` as trials finish, one flushed line each. The file's first
line names what a trial's result depends on besides its seed (planners, execute, config); a
sweep run again with the same settings skips the trials already in the file (resume), and one
with other settings is refused unless started fresh.
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from covillm.config import CellConfig
from covillm.errors import InputError
from covillm.planning.planner import Planner
from covillm.studies.table2 import PlannerResult, TrialResult, run_trial, trial_seed

_PLANNERS: dict[tuple[str, ...], list[Planner]] = {}
"""Planners built once per process (a local model loads once per worker)."""


@dataclass(frozen=True)
class TrialSpec:
    case: int
    product: int
    trial: int
    base_seed: int
    planners: tuple[str, ...]
    execute: bool
    runs: str
    config: CellConfig

    @property
    def key(self) -> str:
        return f"c{self.case}p{self.product}t{self.trial}s{self.base_seed}"

    @property
    def seed(self) -> int:
        return trial_seed(self.case, self.product, self.trial, self.base_seed)


def specs(cases_products: Iterable[tuple[int, int]], trials: int, base_seed: int,
          planners: Sequence[str], execute: bool, runs: Path, config: CellConfig
          ) -> list[TrialSpec]:
    return [
        TrialSpec(c, p, t, base_seed, tuple(planners), execute, str(runs), config)
        for c, p in cases_products
        for t in range(1, trials + 1)
    ]


def use_planners(names: Sequence[str], built: list[Planner]) -> None:
    """Hand already-built planners to this process's :func:`run_spec` (serial runs)."""
    _PLANNERS[tuple(names)] = built


def _planners(spec: TrialSpec) -> list[Planner]:
    from covillm.planning.planner import make_planner

    if spec.planners not in _PLANNERS:
        _PLANNERS[spec.planners] = [make_planner(n, spec.config.planner) for n in spec.planners]
    return _PLANNERS[spec.planners]


def run_spec(spec: TrialSpec) -> dict[str, Any]:
    """One trial, as a JSON-able dict of its :class:`TrialResult` (the unit of every backend)."""
    from covillm.products import get_product

    planners = _planners(spec)
    result = run_trial(get_product(spec.case, spec.product), spec.trial, planners[0],
                       planners[1:], spec.config, Path(spec.runs), spec.execute, spec.base_seed)
    return asdict(result)


def trial_from_dict(d: dict[str, Any]) -> TrialResult:
    fields = dict(d)
    fields["planners"] = [PlannerResult(**p) for p in d.get("planners", [])]
    return TrialResult(**fields)


def comparable(d: dict[str, Any]) -> dict[str, Any]:
    """A trial's result without its wall-clock measurements (what must equal across backends);
    NaN (no localization error to measure) as ``None`` so that equal results compare equal."""
    out = {k: (None if isinstance(v, float) and math.isnan(v) else v)
           for k, v in d.items() if k != "timings"}
    out["planners"] = [{k: v for k, v in p.items() if k != "latency_s"} for p in d["planners"]]
    return out


class ResultStream:
    """``trials.jsonl``: a header line, then one flushed line per finished trial."""

    def __init__(self, path: Path, settings: dict[str, Any], fresh: bool = False) -> None:
        self.path = path
        self.done: dict[str, dict[str, Any]] = {}
        path.parent.mkdir(parents=True, exist_ok=True)
        header = {"sweep": settings}
        if path.exists() and not fresh:
            lines = path.read_text().splitlines()
            try:
                first = json.loads(lines[0]) if lines else None
            except json.JSONDecodeError:
                first = None
            if first != json.loads(json.dumps(header)):
                raise InputError(
                    f"{path} holds trials of a sweep with other planners, execute or config; "
                    "pass --fresh to start over, or another --out"
                )
            for line in lines[1:]:
                try:
                    entry = json.loads(line)
                except json.JSONDecodeError:  # torn last line of a killed sweep
                    continue
                self.done[entry["key"]] = entry["result"]
            return
        with path.open("w") as fh:
            fh.write(json.dumps(header) + "\n")

    def add(self, key: str, result: dict[str, Any]) -> None:
        self.done[key] = result
        with self.path.open("a") as fh:
            fh.write(json.dumps({"key": key, "result": result}) + "\n")


def run_sweep(
    todo: Sequence[TrialSpec],
    stream: ResultStream,
    workers: int = 1,
    ray_address: str | None = None,
    on_trial: Callable[[TrialSpec, dict[str, Any]], None] | None = None,
) -> list[TrialResult]:
    """Run every spec not yet in ``stream``; return all results in ``todo``'s order.

    ``workers`` > 1: a process pool (``forkserver``: workers start from a clean process, not a
    copy of this one with its threads and GL state). ``ray_address``: Ray tasks
    (``"local"`` starts Ray on this machine; else the address of a running cluster).
    """
    pending = [s for s in todo if s.key not in stream.done]

    def finished(spec: TrialSpec, result: dict[str, Any]) -> None:
        stream.add(spec.key, result)
        if on_trial is not None:
            on_trial(spec, result)

    if ray_address is not None:
        from covillm.studies.ray_backend import run_ray

        run_ray(pending, ray_address, finished, workers)
    elif workers <= 1:
        for spec in pending:
            finished(spec, run_spec(spec))
    else:
        _run_pool(pending, workers, finished)
    return [trial_from_dict(stream.done[s.key]) for s in todo]


def _run_pool(pending: Sequence[TrialSpec], workers: int,
              finished: Callable[[TrialSpec, dict[str, Any]], None]) -> None:
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["covillm.studies.sweep"])
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures: dict[Future[dict[str, Any]], TrialSpec] = {
            pool.submit(run_spec, s): s for s in pending
        }
        try:
            while futures:
                done, _ = wait(futures, return_when=FIRST_COMPLETED)
                for f in done:
                    finished(futures.pop(f), f.result())
        except BaseException:
            for f in futures:
                f.cancel()
            raise
