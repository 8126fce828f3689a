"""Fuzz the planning path at scale and count: generated model replies through the LLM planner's
validator, generated operator texts through the rules planner and through ``covillm plan``.

Usage: ``.venv/bin/python bench/fuzz.py [--replies 10000] [--texts 1000] [--cli 1000] [--seed 0]``

Prints, per input kind, how many became plans, questions or typed one-line errors, and the two
numbers that must be 0: violations (a plan outside the detections, the catalog or the skill set)
and tracebacks (any exception that is not a CovillmError, or a traceback printed by the CLI).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT)]

from tests.planning.fuzz_cases import Counts, fuzz_cli, fuzz_replies, fuzz_texts  # noqa: E402


def show(title: str, c: Counts, seconds: float) -> None:
    print(f"\n{title}: {c.total} inputs in {seconds:.1f} s")
    print(f"  plans {c.plans} · questions {c.clarify} · typed errors {c.typed_errors} · "
          f"VIOLATIONS {c.violations} · TRACEBACKS {c.tracebacks}")
    print("  by kind: " + ", ".join(f"{k} {v}" for k, v in sorted(c.by_category.items())))
    for e in c.examples:
        print(f"  ! {e}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--replies", type=int, default=10_000)
    ap.add_argument("--texts", type=int, default=1_000)
    ap.add_argument("--cli", type=int, default=1_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    bad = 0
    for title, run in (
        ("model replies → LLM planner (validator, no retry)",
         lambda: fuzz_replies(args.replies, args.seed)),
        ("operator texts → rules planner", lambda: fuzz_texts(args.texts, args.seed + 1)),
        ("operator texts → covillm plan --json",
         lambda: fuzz_cli(args.cli, tempfile.mkdtemp(prefix="covillm-fuzz-"), args.seed + 2)),
    ):
        t0 = time.perf_counter()
        c = run()
        show(title, c, time.perf_counter() - t0)
        bad += c.violations + c.tracebacks
    print(f"\ntotal violations + tracebacks: {bad}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
