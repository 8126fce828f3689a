"""Seconds per four-part plan of the fine-tuned SmolLM2: llama.cpp (GGUF) vs transformers.

Both planners get the same generated four-part requests (``random_scene`` + ``request``, one
seed) and the same adapter; each is an :class:`~covillm.planning.llm_planner.LLMPlanner` with
the config's retries, so a request's time is the whole ``plan()`` call (retries included), after
one warm-up request that is not counted. Printed per path: model load time, median and mean
seconds per plan (wall), the median CPU seconds of this process per plan (all its threads: on a
shared machine wall time also counts other processes' turns), the median prompt and reply
tokens, right plans (meaningful only for a fully trained adapter), and the ratio of the medians.
The GGUF adapter is exported first when it is missing or older than the adapter.

``--cli K`` also times ``covillm plan --planner local-ft-gguf`` end to end (a fresh process:
imports, model load, the request; wall seconds) on the first K requests, with the system
prompt's saved keys/values removed before the first call (cold) and kept for the rest (warm).

    python bench/local_ft_speed.py --adapter adapters/smollm2-lora --n 8 --threads 2 \
        --gguf-only --serve adapter,merged

``--serve`` times each GGUF serving mode (:data:`SERVE`) on the same requests in one run.
"""

from __future__ import annotations

import argparse
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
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


SERVE = {"adapter": "Q4_1 base + adapter loaded, one forward pass per token",
         "merged": "adapter merged into the F16 base, forced text drafted in batches"}


def gguf_backend(adapter: Path, threads: int, settings: PlannerSettings,
                 base_format: str | None = None, serve: str = "merged") -> Any:
    from covillm.finetune.gguf_export import export_adapter
    from covillm.planning.llm.gguf_ft import GgufFtBackend, adapter_gguf

    path = adapter_gguf(adapter)
    src = adapter / "adapter_model.safetensors"
    if not path.is_file() or path.stat().st_mtime < src.stat().st_mtime:
        export_adapter(adapter)
    merged = serve == "merged"
    return GgufFtBackend(path, n_threads=threads, timeout_s=settings.timeout_s,
                         clarify_margin=settings.clarify_margin, base_format=base_format,
                         merged=merged, draft=merged)


def hf_backend(adapter: Path, threads: int, settings: PlannerSettings) -> Any:
    from covillm.finetune.ft_backend import TransformersBackend

    return TransformersBackend(adapter, threads=threads, timeout_s=settings.timeout_s,
                               clarify_margin=settings.clarify_margin)


def run(name: str, make: Any, todo: list[tuple[Scene, Request]], settings: PlannerSettings
        ) -> dict[str, Any]:
    catalog = load_catalog()
    t0 = time.perf_counter()
    backend = make()
    load = time.perf_counter() - t0
    planner = LLMPlanner(backend, catalog, retries=settings.retries, name=name)
    times, cpu, prompt, reply, first, right, asked = [], [], [], [], [], 0, 0
    for k, (scene, req) in enumerate(todo):
        c0 = time.process_time()
        out = planner.plan(scene.detections, req.messages)
        if k == 0:
            continue  # warm-up
        times.append(out.latency_s)
        cpu.append(time.process_time() - c0)
        prompt.append(sum(c.prompt_tokens for c in planner.calls))
        reply.append(sum(c.completion_tokens for c in planner.calls))
        if planner.calls:
            first.append(planner.calls[0].latency_s)
        got = ([(s.component, s.detection_id) for s in out.result.steps]
               if isinstance(out.result, Plan) else None)
        right += got == req.expected
        asked += got is None
        print(f"  {name}: {out.latency_s:6.2f} s ({cpu[-1]:.2f} s CPU), {out.attempts} call(s), "
              f"{prompt[-1]} prompt + {reply[-1]} reply tokens, "
              f"{'right' if got == req.expected else 'asked' if got is None else 'WRONG'}",
              flush=True)
    backend.close()
    return {"name": name, "load": load, "median": statistics.median(times),
            "mean": statistics.fmean(times), "cpu": statistics.median(cpu),
            "first": statistics.median(first) if first else float("nan"),
            "prompt": statistics.median(prompt), "reply": statistics.median(reply),
            "right": right, "asked": asked, "n": len(times)}


def cli_runs(adapter: Path, todo: list[tuple[Scene, Request]], k: int,
             settings: PlannerSettings) -> list[float]:
    """Wall seconds of ``covillm plan --planner local-ft-gguf`` on the first ``k`` requests
    (the system prompt's saved state removed before the first: a cold first call)."""
    from covillm.perception.detections import write_detections
    from covillm.planning.llm.gguf_ft import default_state_dir

    state = Path(tempfile.mkdtemp(prefix="covillm-state-"))
    env = dict(os.environ, XDG_CACHE_HOME=str(state))
    assert default_state_dir().parent.parent != state  # this process keeps its own cache
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "cell.toml"
        cfg.write_text(f'[planner]\nfinetuned_adapter = "{adapter}"\nretries = {settings.retries}'
                       f'\ntimeout_s = {settings.timeout_s}\n')
        for i, (scene, req) in enumerate(todo[:k]):
            det = write_detections(scene.detections, Path(tmp) / f"det{i}.json")
            cmd = [sys.executable, "-c", "from covillm.cli import main; main()", "plan", "-d",
                   str(det), "--config", str(cfg), "--planner", "local-ft-gguf", "--json"]
            for m in req.messages:
                cmd += ["-s", m]
            t0 = time.perf_counter()
            done = subprocess.run(cmd, env=env, capture_output=True, text=True)
            out.append(time.perf_counter() - t0)
            print(f"  covillm plan ({'cold' if i == 0 else 'warm'} state): {out[-1]:.2f} s, "
                  f"exit {done.returncode}", flush=True)
    shutil.rmtree(state, ignore_errors=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--adapter", type=Path, default=Path(DEFAULT_ADAPTER_DIR))
    ap.add_argument("--n", type=int, default=8, help="requests per path (plus one warm-up)")
    ap.add_argument("--parts", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--gguf-only", action="store_true", help="skip the transformers path")
    ap.add_argument("--retries", type=int, default=None,
                    help="planner retries (default: the config's); 0 times one call per plan")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per call (config's)")
    ap.add_argument("--base-format", default=None, choices=["q8_0", "f16"],
                    help="serve the base re-encoded (--serve adapter only; default: the Q4_1 "
                         "file as shipped)")
    ap.add_argument("--serve", default="merged", help="comma-separated GGUF serving modes, "
                    "each timed on the same requests in this run: " +
                    "; ".join(f"{k}: {v}" for k, v in SERVE.items()))
    ap.add_argument("--cli", type=int, default=0, metavar="K",
                    help="also time `covillm plan` end to end on K requests")
    args = ap.parse_args(argv)
    settings = PlannerSettings()
    if args.retries is not None:
        settings = settings.model_copy(update={"retries": args.retries})
    if args.timeout is not None:
        settings = settings.model_copy(update={"timeout_s": args.timeout})
    todo = cases(args.n, args.seed, args.parts)
    rows = []
    try:
        for serve in args.serve.split(","):
            if serve not in SERVE:
                raise CovillmError(f"unknown --serve {serve!r}; known: {', '.join(SERVE)}")
            rows.append(run(f"gguf {serve}", lambda serve=serve: gguf_backend(
                args.adapter, args.threads, settings,
                args.base_format if serve == "adapter" else None, serve), todo, settings))
        if not args.gguf_only:
            rows.append(run("local-ft", lambda: hf_backend(args.adapter, args.threads,
                                                           settings), todo, settings))
        cli = cli_runs(args.adapter, todo, args.cli, settings) if args.cli else []
    except CovillmError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.n} {args.parts}-part requests (seed {args.seed}), {args.threads} threads, "
          f"adapter {args.adapter}, retries {settings.retries}, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print(f"{'path':15s} {'load s':>7s} {'median s':>9s} {'mean s':>7s} {'CPU s':>6s} "
          f"{'1st call s':>10s} {'prompt':>6s} {'reply':>5s}  right  asked")
    for r in rows:
        print(f"{r['name']:15s} {r['load']:7.2f} {r['median']:9.2f} {r['mean']:7.2f} "
              f"{r['cpu']:6.2f} {r['first']:10.2f} {r['prompt']:6.0f} {r['reply']:5.0f}  "
              f"{r['right']}/{r['n']}  {r['asked']}/{r['n']}")
    if cli:
        warm = f", warm median {statistics.median(cli[1:]):.2f} s" if len(cli) > 1 else ""
        print(f"covillm plan end to end: cold {cli[0]:.2f} s{warm}")
    for r in rows[1:]:
        print(f"median ratio {r['name']} / {rows[0]['name']}: "
              f"{r['median'] / rows[0]['median']:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
