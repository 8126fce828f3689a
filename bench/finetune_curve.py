"""Base vs LoRA-tuned SmolLM2-135M as planner, on held-out synthetic scenes.

Evaluation scenes are ``covillm.finetune.dataset.test_example(i)`` (seeds ``TEST_SEED_BASE + i``,
disjoint from every training seed; 4 parts, solvable requests by default). Each model runs as
:class:`~covillm.planning.llm_planner.LLMPlanner` over
:class:`~covillm.finetune.ft_backend.TransformersBackend` (same greedy, grammar-constrained
decoding, same validator guard, same retries); ``--embedded`` runs the base model through
llama.cpp instead (planner ``local``: the GGUF itself, under the same reply grammar, ~10× faster
on the CPU). Per request:

- ``first right``: the model's first reply, before any check, is exactly the expected plan;
- ``plan right``: the planner's final answer (after guard + retries) is the expected plan;
- ``asked``: the planner ended with a question; ``wrong ok``: an ok plan that is not expected;
- latency: wall time of the whole request (retries included);
- from the first reply, recomputed when summarizing: ``parts+order`` (the components named, in the
  instructed order, ignoring ids) and ``ids`` (parts given their right detection id).

    python bench/finetune_curve.py --label base --n 100 --json out/base.json
    python bench/finetune_curve.py --embedded --label base-gguf --n 100 --json out/gguf.json
    python bench/finetune_curve.py --adapter adapters/smollm2-lora --label ft100 --json out/ft.json
    python bench/finetune_curve.py --summarize out/*.json --plot docs/img/finetune_accuracy.png
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from covillm.catalog import load_catalog
from covillm.errors import CovillmError
from covillm.finetune.dataset import test_example, tune_example
from covillm.finetune.ft_backend import CLARIFY_MARGIN, TransformersBackend
from covillm.planning.llm.base import LLMBackend
from covillm.planning.llm.embedded import EmbeddedBackend
from covillm.planning.llm_planner import LLMPlanner
from covillm.planning.plan import Plan
from covillm.planning.validate import parse_reply


def first_right(raw: str, expected: list[tuple[str, int]] | None) -> bool:
    try:
        reply = parse_reply(raw)
    except ValueError:
        return False
    if expected is None:
        return reply.status == "clarify"
    return reply.status == "ok" and [(s.component, s.detection_id) for s in reply.steps] == expected


def run(args: argparse.Namespace) -> dict[str, Any]:
    catalog = load_catalog()
    backend: LLMBackend
    if args.embedded:
        backend = EmbeddedBackend(timeout_s=args.timeout, n_threads=args.threads)
    else:
        backend = TransformersBackend(args.adapter, timeout_s=args.timeout,
                                      constrained=not args.unconstrained, threads=args.threads,
                                      clarify_margin=args.clarify_margin)
    planner = LLMPlanner(backend, catalog, retries=args.retries, name=args.label)
    rows: list[dict[str, Any]] = []
    out = {"label": args.label, "adapter": args.adapter, "n_train": args.n_train, "rows": rows,
           "parts": args.parts, "retries": args.retries, "impossible": args.impossible,
           "clarify_margin": args.clarify_margin, "scenes": "tune" if args.tune else "test"}
    draw = tune_example if args.tune else test_example
    t_start = time.perf_counter()
    todo = ([int(x) for x in args.indices.split(",")] if args.indices
            else range(args.start, args.start + args.n))
    for i in todo:
        ex = draw(i, catalog, n_parts=args.parts, impossible_rate=args.impossible)
        outcome = planner.plan(ex.scene.detections, ex.words)
        got = ([(s.component, s.detection_id) for s in outcome.result.steps]
               if isinstance(outcome.result, Plan) else None)
        first = planner.calls[0].text if planner.calls else ""
        row = {
            "i": i, "first_right": first_right(first, ex.expected),
            "plan_right": got == ex.expected if ex.expected is not None else not outcome.ok,
            "asked": not outcome.ok, "wrong_ok": outcome.ok and got != ex.expected,
            "latency_s": outcome.latency_s, "attempts": outcome.attempts, "first": first,
            "expected_ask": ex.expected is None,
            "openings": dict(getattr(backend, "openings", {})),
        }
        rows.append(row)
        if args.verbose:
            print(f"{i}: first={row['first_right']} plan={row['plan_right']} "
                  f"{outcome.latency_s:.1f}s {first[:100]}", flush=True)
        if args.json:
            Path(args.json).write_text(json.dumps(out, indent=1))
        if args.budget_s and time.perf_counter() - t_start > args.budget_s:
            break
    return out


def parts_and_ids(raw: str, expected: list[tuple[str, int]] | None) -> tuple[bool, int, int]:
    """``(components right and in order, ids right, parts expected)`` of one first reply."""
    if expected is None:
        return False, 0, 0
    try:
        steps = [(s.component, s.detection_id) for s in parse_reply(raw).steps]
    except ValueError:
        return False, 0, len(expected)
    got = dict(steps)
    return ([c for c, _ in steps] == [c for c, _ in expected],
            sum(got.get(c) == i for c, i in expected), len(expected))


def summary(result: dict[str, Any]) -> dict[str, Any]:
    rows = result["rows"]
    n = len(rows)
    lat = [r["latency_s"] for r in rows]
    catalog = load_catalog()
    draw = tune_example if result.get("scenes") == "tune" else test_example
    split = [parts_and_ids(r["first"], draw(r["i"], catalog, n_parts=result.get("parts", 4),
                                            impossible_rate=0.0).expected)
             for r in rows] if result.get("impossible", 0.0) == 0.0 else []
    return {
        "parts_right": sum(p for p, _, _ in split),
        "ids_right": sum(i for _, i, _ in split), "ids_total": sum(t for _, _, t in split),
        "label": result["label"], "n": n,
        "first_right": sum(r["first_right"] for r in rows),
        "plan_right": sum(r["plan_right"] for r in rows),
        "asked": sum(r["asked"] for r in rows), "wrong_ok": sum(r["wrong_ok"] for r in rows),
        "latency_mean_s": statistics.fmean(lat) if lat else float("nan"),
        "latency_p50_s": statistics.median(lat) if lat else float("nan"),
        "n_train": result.get("n_train"),
        # the reply format, or what a result file says of it (e.g. which decoding checks ran)
        "format": result.get("format") or ("checked trace" if any(
            r["first"].startswith('{"parts"') for r in rows) else "plan only"),
    }


def _ask_lead(row: dict[str, Any]) -> float:
    """How far asking led the best plan opening, in nats (``ℓ(ask) − max ℓ(plan openings)``)."""
    o = row["openings"]
    return float(o["ask"] - max(v for k, v in o.items() if k != "ask"))


def margin_sweep(rows: list[dict[str, Any]], margins: tuple[float, ...] = (0, 1, 2, 3, 4, 6, 8)
                 ) -> None:
    """How the opening decision would fall at other clarify margins (from each row's ``ℓ(o)``):
    solvable requests that would open by asking, impossible ones that would open with a plan."""
    scored = [r for r in rows if len(r.get("openings", {})) >= 2 and "ask" in r["openings"]]
    if not scored:
        return
    n_ask = sum(r["expected_ask"] for r in scored)
    print(f"opening decision over {len(scored)} requests ({n_ask} need a question):")
    for m in margins:
        wrong_ask = sum(_ask_lead(r) > m for r in scored if not r["expected_ask"])
        wrong_plan = sum(_ask_lead(r) <= m for r in scored if r["expected_ask"])
        print(f"  margin {m:>4g} nats: {wrong_ask} solvable would ask, "
              f"{wrong_plan} impossible would plan")
    gaps = [_ask_lead(r) for r in scored if not r["expected_ask"]]
    if gaps:
        print(f"  no solvable request opens by asking from margin {max(gaps):.2f} nats "
              "(impossible ones that open with a plan are left to the guard)")


def print_table(sums: list[dict[str, Any]]) -> None:
    print(f"{'model':<10} {'n':>4} {'first right':>12} {'plan right':>12} {'asked':>6} "
          f"{'wrong ok':>9} {'lat mean':>9} {'lat p50':>8} {'parts+order':>12} {'ids':>10}")
    for s in sums:
        n = max(1, s["n"])
        print(f"{s['label']:<10} {s['n']:>4} {s['first_right']:>5} ({s['first_right'] / n:5.1%})"
              f" {s['plan_right']:>4} ({s['plan_right'] / n:5.1%}) {s['asked']:>6} "
              f"{s['wrong_ok']:>9} {s['latency_mean_s']:>8.2f}s {s['latency_p50_s']:>7.2f}s"
              f" {s['parts_right']:>12} {s['ids_right']:>4}/{s['ids_total']:<5}")
    base = next((s for s in sums if s["label"] == "base"), None)
    if base and base["plan_right"]:
        for s in sums:
            if s is not base:
                ratio = (s["plan_right"] / max(1, s["n"])) / (base["plan_right"] / base["n"])
                print(f"{s['label']}: plan-right rate {ratio:.1f}x the base model's")


def plot(sums: list[dict[str, Any]], path: Path) -> None:
    """Accuracy against training examples, one line pair per reply format (the base model,
    0 examples, starts every line)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = [s for s in sums if not s["n_train"]]
    formats = sorted({s["format"] for s in sums if s["n_train"]}) or ["plan only"]
    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=120)
    for k, fmt in enumerate(formats):
        pts = sorted(((s["n_train"] or 0), s) for s in [*base, *(x for x in sums
                     if x["n_train"] and x["format"] == fmt)])
        xs = [p[0] for p in pts]
        c = f"C{k}"
        ax.plot(xs, [100 * s["plan_right"] / max(1, s["n"]) for _, s in pts], "o-", c=c,
                label=f"{fmt}: whole plan right")
        ax.plot(xs, [100 * s["ids_right"] / max(1, s["ids_total"]) for _, s in pts], "s--", c=c,
                alpha=0.6, label=f"{fmt}: each part's id right")
    ax.axhline(25, ls=":", c="grey", lw=1, label="an id guessed (1 in 4)")
    ax.set_xscale("symlog", linthresh=25)
    ticks = sorted({s["n_train"] or 0 for s in sums})
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.minorticks_off()
    ax.set_xlabel("training examples (0 = base model)")
    ax.set_ylabel("% of 4-part requests (ids: of parts)")
    ns = sorted(s["n"] for s in sums)
    n_txt = f"{ns[0]}" if ns[0] == ns[-1] else f"{ns[0]}-{ns[-1]}"
    ax.set_title(f"SmolLM2-135M LoRA, {n_txt} held-out requests per point")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    print(f"wrote {path}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--adapter", default=None, help="LoRA adapter dir (none: the base model)")
    ap.add_argument("--label", default=None)
    ap.add_argument("--n-train", type=int, default=None, help="examples the adapter saw")
    ap.add_argument("--n", type=int, default=100, help="test requests")
    ap.add_argument("--start", type=int, default=0, help="first test index")
    ap.add_argument("--indices", default=None, help="these test indices instead (e.g. 3,8,14)")
    ap.add_argument("--parts", type=int, default=4)
    ap.add_argument("--impossible", type=float, default=0.0, help="share needing a question")
    ap.add_argument("--retries", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--budget-s", type=float, default=0.0, help="stop after this many seconds")
    ap.add_argument("--embedded", action="store_true",
                    help="base model via llama.cpp (planner `local`), not transformers")
    ap.add_argument("--threads", type=int, default=1, help="CPU threads of the model")
    ap.add_argument("--unconstrained", action="store_true", help="plain greedy decoding")
    ap.add_argument("--clarify-margin", type=float, default=CLARIFY_MARGIN,
                    help="nats by which asking must beat planning at the opening "
                    "(default: planner.clarify_margin's)")
    ap.add_argument("--tune", action="store_true",
                    help="tuning scenes (seeds TUNE_SEED_BASE + i) instead of test scenes")
    ap.add_argument("--json", default=None, help="write per-request results here")
    ap.add_argument("--summarize", nargs="*", default=None, help="result JSON files to tabulate")
    ap.add_argument("--plot", default=None, help="accuracy vs training examples PNG")
    ap.add_argument("-v", "--verbose", action="store_true")
    args = ap.parse_args(argv)
    if args.summarize is not None:
        results = [json.loads(Path(p).read_text()) for p in args.summarize]
        sums = [summary(r) for r in results]
        print_table(sums)
        for r in results:
            margin_sweep(r["rows"])
        if args.plot:
            plot(sums, Path(args.plot))
        return 0
    args.label = args.label or ("base" if args.adapter is None else Path(args.adapter).name)
    if args.adapter is None and args.n_train is None:
        args.n_train = 0
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        result = run(args)
    except CovillmError as exc:
        print(f"finetune_curve: {exc}", file=sys.stderr)
        return 2
    print_table([summary(result)])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
