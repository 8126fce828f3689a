"""The paper's evaluation (Table 2), reproduced in the twin and extended.

For every case (1–3) and product (1–3) of Table 1 and every trial, a new random layout is staged
and new operator phrasing generated. One trial runs the whole loop once with the reference
planner (scan → burst → filters → localization → words → plan → pick and insert → physics check),
then hands the *same* detections and words to every other planner, so planners are compared on
identical inputs. A plan is correct when it is ``ok`` and its steps are the product's parts in
order, each on the detection that really is that part.

Besides Table 2 (correct plans / trials per case and planner) it measures detection recall,
base-frame localization error, end-to-end assembly success (from the physics) and latency per stage.
"""

from __future__ import annotations

import csv
import json
import random
import statistics
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from covillm.cell.loop import AssemblyLoop
from covillm.cell.operator import Operator
from covillm.cell.records import RunRecord
from covillm.cell.simulated_operator import SimulatedOperator, match_truth
from covillm.cell.twin_adapter import twin_loop_cell
from covillm.config import CellConfig
from covillm.perception.detections import DetectionsFile, read_detections
from covillm.planning.plan import Plan
from covillm.planning.planner import Planner
from covillm.products import Product
from covillm.twin.cell import TwinCell
from covillm.twin.success import part_in_slot


@dataclass
class PlannerResult:
    planner: str
    correct: bool
    status: str
    latency_s: float
    tokens: int


@dataclass
class TrialResult:
    case: int
    product: int
    trial: int
    seed: int
    parts: list[str]
    words: str
    recall: float
    false_detections: int
    loc_error_mm: float
    assembled: bool
    loop_status: str
    timings: dict[str, float]
    planners: list[PlannerResult] = field(default_factory=list)


def trial_seed(case: int, product: int, trial: int, base: int = 0) -> int:
    return base * 100_000 + case * 10_000 + product * 1_000 + trial


def plan_is_correct(result: object, expected: Sequence[tuple[str, int]]) -> bool:
    return isinstance(result, Plan) and [
        (s.component, s.detection_id) for s in result.steps
    ] == list(expected)


def run_trial(
    product: Product,
    trial: int,
    reference: Planner,
    others: Sequence[Planner],
    config: CellConfig,
    runs: Path,
    execute: bool = True,
    base_seed: int = 0,
) -> TrialResult:
    from rich.console import Console

    seed = trial_seed(product.case, product.product, trial, base_seed)
    parts = list(product.parts)
    quiet = Console(quiet=True)
    with TwinCell(config, parts, seed) as twin:
        twin.robot.connect()
        truth = [(t.name, t.top_center) for t in twin.ground_truth()]
        operator = SimulatedOperator(lambda: truth, parts, random.Random(seed))
        record = RunRecord.create(
            runs, kind="bench", product=product.label, planner=reference.name, seed=seed
        )
        cell = twin_loop_cell(twin, in_order=False)
        if not execute:
            cell.verify = None
        loop = AssemblyLoop(cell, reference, operator, config, record, quiet)
        if not execute:
            loop.operator = _NoApprove(operator)
        result = loop.run()
        assembled = (
            execute
            and result.status == "success"
            and all(part_in_slot(twin.scene, n) for n in parts)
        )
    det_path = record.path("detections.json")
    recall, false_dets, err_mm = 0.0, 0, float("nan")
    planners: list[PlannerResult] = []
    words = ""
    if det_path.exists():
        detections = read_detections(det_path)
        labels = match_truth(detections, truth)
        recall = len(labels) / len(parts)
        false_dets = len(detections.detections) - len(labels)
        errs = [
            float(np.linalg.norm(np.asarray(detections.by_id(i).base_m) - np.asarray(p)))
            for i, name in labels.items()
            for n, p in truth
            if n == name
        ]
        err_mm = max(errs) * 1000 if errs else float("nan")
        if operator.request is not None:
            words = " | ".join(operator.request.messages)
            expected = operator.request.expected or []
            ref_outcome = _read_outcome(record)
            planners.append(
                PlannerResult(
                    reference.name,
                    plan_is_correct(result.plan, expected),
                    "ok" if result.plan else result.status,
                    ref_outcome[0],
                    ref_outcome[1],
                )
            )
            for other in others:
                outcome = other.plan(detections, operator.request.messages)
                planners.append(
                    PlannerResult(
                        other.name,
                        plan_is_correct(outcome.result, expected),
                        outcome.result.status,
                        outcome.latency_s,
                        outcome.prompt_tokens + outcome.completion_tokens,
                    )
                )
    return TrialResult(
        product.case,
        product.product,
        trial,
        seed,
        parts,
        words,
        recall,
        false_dets,
        err_mm,
        assembled,
        result.status,
        result.timings,
        planners,
    )


def _read_outcome(record: RunRecord) -> tuple[float, int]:
    path = record.path("llm.jsonl")
    if not path.exists():
        return 0.0, 0
    latency, tokens = 0.0, 0
    for line in path.read_text().splitlines():
        entry = json.loads(line)
        latency += float(entry.get("latency_s", 0.0))
        tokens += int(entry.get("prompt_tokens", 0)) + int(entry.get("completion_tokens", 0))
    return latency, tokens


class _NoApprove(Operator):
    """Plan only: the same words, but the operator declines, so nothing moves (``--no-execute``)."""

    def __init__(self, inner: SimulatedOperator) -> None:
        self.inner = inner

    def words(self, detections: DetectionsFile) -> str:
        return self.inner.words(detections)

    def answer(self, question: str) -> str | None:
        return self.inner.answer(question)

    def approve(self, plan: Plan) -> bool:
        return False


def run_bench(
    products: Sequence[Product],
    trials: int,
    reference: Planner,
    others: Sequence[Planner],
    config: CellConfig,
    runs: Path,
    execute: bool = True,
    base_seed: int = 0,
    progress: Callable[[str], None] | None = None,
) -> list[TrialResult]:
    out = []
    for product in products:
        for t in range(1, trials + 1):
            r = run_trial(product, t, reference, others, config, runs, execute, base_seed)
            out.append(r)
            if progress:
                progress(f"{product.label} trial {t}: {r.loop_status}")
    return out


# ---------------------------------------------------------------------------- reporting


def table2(results: Sequence[TrialResult]) -> dict[str, dict[int, tuple[int, int]]]:
    """planner → case → (correct, trials)."""
    table: dict[str, dict[int, tuple[int, int]]] = {}
    for r in results:
        for p in r.planners:
            c, n = table.setdefault(p.planner, {}).get(r.case, (0, 0))
            table[p.planner][r.case] = (c + int(p.correct), n + 1)
    return table


def _pct(values: Sequence[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


def summary(results: Sequence[TrialResult]) -> dict[str, object]:
    stages: dict[str, list[float]] = {}
    for r in results:
        for name, dt in r.timings.items():
            key = name.split()[0]
            stages.setdefault(key, []).append(dt)
    latency = {
        p: {"median_s": _pct(v, 50), "p95_s": _pct(v, 95)}
        for p, v in _planner_latencies(results).items()
    }
    errs = [r.loc_error_mm for r in results if not np.isnan(r.loc_error_mm)]
    return {
        "trials": len(results),
        "table2": {p: {str(c): list(v) for c, v in t.items()} for p, t in table2(results).items()},
        "detection_recall": statistics.fmean(r.recall for r in results) if results else 0.0,
        "false_detections": sum(r.false_detections for r in results),
        "loc_error_mm_max": max(errs) if errs else float("nan"),
        "loc_error_mm_median": _pct(errs, 50),
        "assembly_success": sum(r.assembled for r in results) / len(results) if results else 0.0,
        "stage_latency_s": {
            k: {"median": _pct(v, 50), "p95": _pct(v, 95)} for k, v in stages.items()
        },
        "planner_latency": latency,
    }


def _planner_latencies(results: Sequence[TrialResult]) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for r in results:
        for p in r.planners:
            out.setdefault(p.planner, []).append(p.latency_s)
    return out


def write_results(results: Sequence[TrialResult], out: Path) -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "bench.json", "csv": out / "trials.csv", "png": out / "bench.png"}
    paths["json"].write_text(
        json.dumps({"summary": summary(results), "trials": [asdict(r) for r in results]}, indent=2)
        + "\n"
    )
    with paths["csv"].open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            [
                "case",
                "product",
                "trial",
                "seed",
                "planner",
                "correct",
                "status",
                "latency_s",
                "tokens",
                "recall",
                "false_detections",
                "loc_error_mm",
                "assembled",
            ]
        )
        for r in results:
            for p in r.planners:
                w.writerow(
                    [
                        r.case,
                        r.product,
                        r.trial,
                        r.seed,
                        p.planner,
                        int(p.correct),
                        p.status,
                        f"{p.latency_s:.4f}",
                        p.tokens,
                        f"{r.recall:.3f}",
                        r.false_detections,
                        f"{r.loc_error_mm:.2f}",
                        int(r.assembled),
                    ]
                )
    plot(results, paths["png"])
    return paths


def plot(results: Sequence[TrialResult], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t2 = table2(results)
    planners = sorted(t2)
    cases = sorted({r.case for r in results})
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    width = 0.8 / max(1, len(planners))
    for i, p in enumerate(planners):
        acc = [100 * t2[p].get(c, (0, 1))[0] / max(1, t2[p].get(c, (0, 1))[1]) for c in cases]
        axes[0].bar(np.arange(len(cases)) + i * width, acc, width, label=p)
    axes[0].set_xticks(np.arange(len(cases)) + width * (len(planners) - 1) / 2)
    axes[0].set_xticklabels([f"Case {c}" for c in cases])
    axes[0].set_ylabel("correct plans (%)")
    axes[0].set_ylim(0, 105)
    axes[0].legend(fontsize=8)
    axes[0].set_title("Plan accuracy (Table 2)")
    stages: dict[str, list[float]] = {}
    for r in results:
        for name, dt in r.timings.items():
            stages.setdefault(name.split()[0], []).append(dt * 1000)
    keys = [k for k in ("capture", "localize", "plan", "pick", "place", "check") if k in stages]
    axes[1].boxplot([stages[k] for k in keys], tick_labels=keys)
    axes[1].set_yscale("log")
    axes[1].set_ylabel("time per stage (ms, twin)")
    axes[1].set_title("Latency per stage")
    errs = [r.loc_error_mm for r in results if not np.isnan(r.loc_error_mm)]
    axes[2].hist(errs, bins=20, color="tab:green")
    axes[2].set_xlabel("max base-frame error per trial (mm)")
    axes[2].set_title("Localization error")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
