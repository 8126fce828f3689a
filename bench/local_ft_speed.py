"""Seconds per four-part plan of the fine-tuned SmolLM2: llama.cpp (GGUF) vs transformers.

Both planners get the same generated four-part requests (``random_scene`` + ``request``, one
seed) and the same adapter; each is an :class:`~covillm.planning.llm_planner.LLMPlanner` with
the config's retries, so a request's time is the whole ``plan()`` call (retries included), after
one warm-up request that is not counted. Printed per path: model load time, median and mean
seconds per plan, right plans (meaningful only for a fully trained adapter), and the ratio of
the medians. The GGUF adapter is exported first when it is missing or older than the adapter.

    python bench/local_ft_speed.py --adapter adapters/smollm2-lora --n 8 --threads 2
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from covillm.catalog import load_catalog
from covillm.config import DEFAULT_ADAPTER_DIR, PlannerSettings
from covillm.errors import CovillmError
from covillm.planning.llm_planner import LLMPlanner
from covillm.planning.plan import Plan
from covillm.synth.phrasing import Request, request
from covillm.synth.scenes import Scene, random_scene


def cases(n: int, seed: int, parts: int) -> list[tuple[Scene, Request]]:
    catalog = load_catalog()
    rng = random.Random(seed)
    out = []
    for _ in range(n + 1):  # the first one warms up
        scene = random_scene(rng, parts, catalog)
        out.append((scene, request(scene, rng)))
    return out


def gguf_backend(adapter: Path, threads: int, settings: PlannerSettings) -> Any:
    from covillm.finetune.gguf_export import export_adapter
    from covillm.planning.llm.gguf_ft import GgufFtBackend, adapter_gguf

    path = adapter_gguf(adapter)
    src = adapter / "adapter_model.safetensors"
    if not path.is_file() or path.stat().st_mtime < src.stat().st_mtime:
        export_adapter(adapter)
    return GgufFtBackend(path, n_threads=threads, timeout_s=settings.timeout_s,
                         clarify_margin=settings.clarify_margin)


def hf_backend(adapter: Path, threads: int, settings: PlannerSettings) -> Any:
    from covillm.finetune.ft_backend import TransformersBackend

    return TransformersBackend(adapter, threads=threads, timeout_s=settings.timeout_s,
                               clarify_margin=settings.clarify_margin)


def run(name: str, make: Any, todo: list[tuple[Scene, Request]]) -> dict[str, Any]:
    catalog = load_catalog()
    settings = PlannerSettings()
    t0 = time.perf_counter()
    backend = make()
    load = time.perf_counter() - t0
    planner = LLMPlanner(backend, catalog, retries=settings.retries, name=name)
    times, right, asked = [], 0, 0
    for k, (scene, req) in enumerate(todo):
        out = planner.plan(scene.detections, req.messages)
        if k == 0:
            continue  # warm-up
        times.append(out.latency_s)
        got = ([(s.component, s.detection_id) for s in out.result.steps]
               if isinstance(out.result, Plan) else None)
        right += got == req.expected
        asked += got is None
        print(f"  {name}: {out.latency_s:6.2f} s, {out.attempts} call(s), "
              f"{'right' if got == req.expected else 'asked' if got is None else 'WRONG'}",
              flush=True)
    backend.close()
    return {"name": name, "load": load, "median": statistics.median(times),
            "mean": statistics.fmean(times), "right": right, "asked": asked, "n": len(times)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--adapter", type=Path, default=Path(DEFAULT_ADAPTER_DIR))
    ap.add_argument("--n", type=int, default=8, help="requests per path (plus one warm-up)")
    ap.add_argument("--parts", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--gguf-only", action="store_true", help="skip the transformers path")
    args = ap.parse_args(argv)
    settings = PlannerSettings()
    todo = cases(args.n, args.seed, args.parts)
    rows = []
    try:
        rows.append(run("local-ft-gguf", lambda: gguf_backend(args.adapter, args.threads,
                                                              settings), todo))
        if not args.gguf_only:
            rows.append(run("local-ft", lambda: hf_backend(args.adapter, args.threads,
                                                           settings), todo))
    except CovillmError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.n} {args.parts}-part requests (seed {args.seed}), {args.threads} threads, "
          f"adapter {args.adapter}, retries {settings.retries}")
    print(f"{'path':15s} {'load s':>7s} {'median s':>9s} {'mean s':>7s}  right  asked")
    for r in rows:
        print(f"{r['name']:15s} {r['load']:7.2f} {r['median']:9.2f} {r['mean']:7.2f}  "
              f"{r['right']}/{r['n']}  {r['asked']}/{r['n']}")
    if len(rows) == 2:
        print(f"median ratio transformers / gguf: {rows[1]['median'] / rows[0]['median']:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
