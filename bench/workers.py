"""``covillm bench --workers N`` against the serial bench, measured in one run.

Usage: ``.venv/bin/python bench/workers.py [--trials 3] [--workers 2] [--cases 1,2,3]
[--products 1,2,3] [--planners rules] [--no-execute]``

Runs the same sweep twice as subprocesses (serial first, then ``--workers N``), each into a
fresh folder, and prints both wall times, their ratio (target ≤ 0.6 with 2 workers on 2 free
cores), the machine's load average before and after, and whether every trial's result (all but
wall-clock timings) is identical.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[1] / "src")
sys.path.insert(0, SRC)

from covillm.studies.sweep import comparable  # noqa: E402

TARGET = 0.6


def _sweep(out: Path, args: argparse.Namespace, workers: int) -> float:
    cmd = [sys.executable, "-c", "from covillm.cli import main; main()", "bench",
           "--trials", str(args.trials), "--cases", args.cases, "--products", args.products,
           "--planners", args.planners,
           "--out", str(out / "out"), "--runs", str(out / "runs"), "--workers", str(workers)]
    if args.no_execute:
        cmd.append("--no-execute")
    t0 = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])}
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t0


def _results(out: Path) -> dict[str, dict[str, object]]:
    lines = (out / "out" / "trials.jsonl").read_text().splitlines()[1:]
    return {e["key"]: comparable(e["result"]) for e in map(json.loads, lines)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cases", default="1,2,3")
    ap.add_argument("--products", default="1,2,3")
    ap.add_argument("--planners", default="rules")
    ap.add_argument("--no-execute", action="store_true")
    args = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="covillm-bench-workers-"))
    load0 = os.getloadavg()
    serial = _sweep(root / "serial", args, 1)
    parallel = _sweep(root / "parallel", args, args.workers)
    load1 = os.getloadavg()
    a, b = _results(root / "serial"), _results(root / "parallel")
    same = a == b
    print(f"sweep: trials {args.trials} × cases {args.cases} × products {args.products}, "
          f"planners {args.planners}, execute {not args.no_execute}: {len(a)} trials")
    print(f"cpus {os.cpu_count()}, load average before {load0[0]:.2f}, after {load1[0]:.2f}")
    print(f"serial      {serial:8.1f} s")
    print(f"workers {args.workers:<3} {parallel:8.1f} s")
    print(f"ratio {parallel / serial:.3f} (target ≤ {TARGET})")
    print(f"per-trial results identical: {same} ({len(a)} vs {len(b)} trials)")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
