"""Plan accuracy and latency of the planners on generated scenes and the hand-written set.

    python bench/grounding.py [--scenes 300] [--planners rules,local,openai] [--seed 0]

For 2, 3 and 4 parts: ``--scenes`` random scenes (scatter, row, column and grid layouts) with an
operator request phrased by :mod:`covillm.synth.phrasing`; a plan counts when its steps
(component, detection) equal the truth in order. Then impossible requests (unknown part, no
instruction, contradiction, ambiguous name or location, pointing at nothing, an instructed part
never located) that must come back as a question. Then the hand-written requests in
``tests/grounding/data/requests.jsonl`` (set A, written before the grounder was tuned),
``requests_b.jsonl`` … ``requests_m.jsonl`` (sets B to M, each written before the round of
fixes that followed it; their first, untuned scores are in ``tests/grounding/data/README.md``).
Prints a table per planner: accuracy, questions asked when needed, wrong plans (a plan that is
not the truth: never acceptable), wall-clock latency median and p95, and the p95 of CPU time (on
a shared machine the wall p95 mostly measures the scheduler). ``--llm-limit`` caps the cases
per set for LLM planners.

Generated sets also come per phrase family (:data:`covillm.synth.families.FAMILIES`,
``--family-scenes`` requests each). With ``--lofo``, each fine-tuned planner (``local-ft``,
``local-ft-gguf``) is also scored leave-one-family-out: for every family ``F`` an adapter trained
without ``F`` (``--lofo-adapters DIR/F``, trained there first when missing: ``--lofo-examples``
examples, ``--lofo-steps`` steps; :mod:`covillm.finetune.lofo`) plans ``--lofo-n`` requests of
``F`` alone, on evaluation scenes.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from covillm.catalog import load_catalog
from covillm.config import PlannerSettings
from covillm.planning.plan import Plan
from covillm.planning.planner import Planner, PlanningError, PlanOutcome, make_planner
from covillm.synth import impossible, phrasing
from covillm.synth.families import FAMILIES
from covillm.synth.scenes import Scene, build_scene, random_scene

FINE_TUNED = ("local-ft", "local-ft-gguf")

HERE = Path(__file__).resolve().parents[1]
DATA = HERE / "tests" / "grounding" / "data"
HAND = {f"hand-written {p.stem.removeprefix('requests_').upper() if '_' in p.stem else 'A'}": p
        for p in sorted(DATA.glob("requests*.jsonl"), key=lambda p: (len(p.stem), p.stem))}
"""Every hand-written set: ``requests.jsonl`` is set A, ``requests_x.jsonl`` set X."""


@dataclass
class Row:
    planner: str
    set: str
    n: int
    accuracy: float
    wrong_plans: int
    questions: str
    median_ms: float
    p95_ms: float
    cpu_p95_ms: float


def _steps(outcome: PlanOutcome) -> list[tuple[str, int]] | None:
    if not isinstance(outcome.result, Plan):
        return None
    return [(s.component, s.detection_id) for s in outcome.result.steps]


def _p95(xs: list[float]) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(0.95 * (len(xs) - 1)))]


def cases(n_scenes: int, seed: int, family_scenes: int = 0
          ) -> dict[str, list[tuple[Scene, phrasing.Request]]]:
    catalog = load_catalog()
    rng = random.Random(seed)
    out: dict[str, list[tuple[Scene, phrasing.Request]]] = {}
    for n in (2, 3, 4):
        out[f"{n} parts"] = []
        for _ in range(n_scenes):
            scene = random_scene(rng, n, catalog)
            out[f"{n} parts"].append((scene, phrasing.request(scene, rng)))
    imp = []
    for k in range(max(n_scenes, 70)):
        kind = impossible.IMPOSSIBLE_KINDS[k % len(impossible.IMPOSSIBLE_KINDS)]
        scene = random_scene(rng, rng.choice((2, 3, 4)), catalog)
        imp.append(impossible.impossible(scene, rng, kind, catalog))
    out["impossible"] = imp
    for name, make in FAMILIES.items():
        fam: list[tuple[Scene, phrasing.Request]] = []
        for _ in range(50 * family_scenes):
            if len(fam) == family_scenes:
                break
            scene = random_scene(rng, rng.choice((2, 3, 4)), catalog)
            req = make(scene, rng)
            if req is not None:
                fam.append((scene, req))
        if fam:
            out[f"family {name}"] = fam
    for label, path in HAND.items():
        hand = []
        for line in path.read_text().splitlines():
            r = json.loads(line)
            sc = build_scene([(c, u, v) for _, c, u, v in r["parts"]], catalog,
                             ids=[i for i, *_ in r["parts"]])
            exp = (None if r["expected"] == "clarify"
                   else [(str(c), int(d)) for c, d in r["expected"]])
            hand.append((sc, phrasing.Request(r["messages"], exp, r["id"])))
        out[label] = hand
    return out


def run(planner: Planner, data: dict[str, list[tuple[Scene, phrasing.Request]]],
        verbose: bool) -> Iterator[Row]:
    """One row per set, yielded as soon as the set is done (LLM planners take a while)."""
    for level, items in data.items():
        right = wrong_plans = questions_needed = questions_asked = 0
        lat: list[float] = []
        cpu: list[float] = []
        for scene, req in items:
            c0 = time.process_time()
            out = planner.plan(scene.detections, req.messages)
            cpu.append(time.process_time() - c0)
            lat.append(out.latency_s)
            got = _steps(out)
            if req.expected is None:
                questions_needed += 1
                if got is None:
                    questions_asked += 1
                    right += 1
                else:
                    wrong_plans += 1
            elif got == req.expected:
                right += 1
            elif got is not None:
                wrong_plans += 1
            if verbose and (got != req.expected):
                print(f"  [{level}/{req.kind}] {req.messages!r}\n    expected {req.expected}"
                      f"\n    got {got} {getattr(out.result, 'question', '')}", file=sys.stderr)
        yield Row(planner.name, level, len(items), right / len(items), wrong_plans,
                  f"{questions_asked}/{questions_needed}", 1000 * statistics.median(lat),
                  1000 * _p95(lat), 1000 * _p95(cpu))


def lofo_rows(name: str, settings: PlannerSettings, root: Path, run_cfg: Any,
              families: list[str], n: int, verbose: bool) -> Iterator[Row]:
    """Leave-one-family-out rows of fine-tuned planner ``name``: per family, the adapter
    trained without it plans ``n`` requests of that family alone."""
    from covillm.finetune.lofo import adapter_for, held_out_cases

    catalog = load_catalog()
    for fam in families:
        t0 = time.perf_counter()
        adapter, trained = adapter_for(fam, root, run_cfg, gguf=name == "local-ft-gguf",
                                       catalog=catalog)
        print(f"<!-- lofo {fam}: adapter {adapter} ({'trained now' if trained else 'given'}, "
              f"{time.perf_counter() - t0:.0f} s) -->", flush=True)
        planner = make_planner(name, settings.model_copy(
            update={"finetuned_adapter": str(adapter)}), catalog)
        for row in run(planner, {f"held out: {fam}": held_out_cases(fam, n, catalog)},
                       verbose):
            row.planner = f"{name} (lofo)"
            yield row


def _print(r: Row) -> None:
    print(f"| {r.planner} | {r.set} | {r.n} | {100 * r.accuracy:.1f} % "
          f"| {r.questions} | {r.wrong_plans} | {r.median_ms:.2f} | {r.p95_ms:.2f} "
          f"| {r.cpu_p95_ms:.2f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", type=int, default=300, help="scenes per part count (>= 300)")
    ap.add_argument("--planners", default="rules", help="comma list: rules,local,openai,auto")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--verbose", action="store_true", help="print every miss to stderr")
    ap.add_argument("--llm-limit", type=int, default=None,
                    help="cases per set for LLM planners (they take seconds per request)")
    ap.add_argument("--sets", default=None,
                    help="comma list of set-name prefixes to run (e.g. 'hand-written')")
    ap.add_argument("--family-scenes", type=int, default=60,
                    help="generated requests per phrase family (0: none)")
    ap.add_argument("--lofo", action="store_true",
                    help="leave-one-family-out scores for local-ft / local-ft-gguf")
    ap.add_argument("--lofo-adapters", type=Path, default=Path("adapters/lofo"),
                    help="DIR/<family>: the adapter trained without that family")
    ap.add_argument("--lofo-examples", type=int, default=400)
    ap.add_argument("--lofo-steps", type=int, default=360)
    ap.add_argument("--lofo-families", default=",".join(FAMILIES), help="comma list")
    ap.add_argument("--lofo-n", type=int, default=30, help="held-out requests per family")
    ap.add_argument("--adapter", type=Path, default=None,
                    help="LoRA adapter dir for local-ft / local-ft-gguf (default: the config's)")
    ap.add_argument("--timeout", type=float, default=None,
                    help="seconds per LLM call (default: the config's)")
    ap.add_argument("--threads", type=int, default=None,
                    help="llama.cpp threads of local-ft-gguf (default: the config's)")
    ap.add_argument("--retries", type=int, default=None,
                    help="LLM planner retries after a rejected reply (default: the config's)")
    args = ap.parse_args()
    data = cases(args.scenes, args.seed, args.family_scenes)
    if args.sets:
        keep = tuple(p.strip() for p in args.sets.split(","))
        data = {k: v for k, v in data.items() if k.startswith(keep)}
    settings = PlannerSettings()
    if args.adapter is not None:
        settings = settings.model_copy(update={"finetuned_adapter": str(args.adapter)})
    if args.retries is not None:
        settings = settings.model_copy(update={"retries": args.retries})
    if args.timeout is not None:
        settings = settings.model_copy(update={"timeout_s": args.timeout})
    if args.threads is not None:
        settings = settings.model_copy(update={"threads": args.threads})
    print("| planner | set | n | accuracy | questions asked / needed | wrong plans "
          "| median ms | p95 ms | CPU p95 ms |\n|---|---|---|---|---|---|---|---|---|")
    for name in args.planners.split(","):
        try:
            planner = make_planner(name.strip(), settings, load_catalog())
        except PlanningError as exc:
            print(f"| {name} | skipped: {exc} | | | | | | | |")
            continue
        subset = data
        if name.strip() != "rules" and args.llm_limit:
            subset = {k: v[: args.llm_limit] for k, v in data.items()}
        t0 = time.perf_counter()
        for r in run(planner, subset, args.verbose):
            _print(r)
        if args.lofo and name.strip() in FINE_TUNED:
            from covillm.finetune.lofo import HeldOutRun

            cfg = HeldOutRun(examples=args.lofo_examples, steps=args.lofo_steps)
            for r in lofo_rows(name.strip(), settings, args.lofo_adapters, cfg,
                               args.lofo_families.split(","), args.lofo_n, args.verbose):
                _print(r)
        print(f"<!-- {name}: {time.perf_counter() - t0:.1f} s total -->")


if __name__ == "__main__":
    main()
