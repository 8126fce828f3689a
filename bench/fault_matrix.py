"""The fault matrix of ``tests/cell/test_fault_matrix.py``, run once and printed as the markdown
table of ``docs/reliability.md`` (every stage × every fault kind; ✓ when every property holds).

Usage: ``.venv/bin/python bench/fault_matrix.py``
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "src"), str(ROOT)]

from tests.cell.fault_harness import markdown, render_scene, run_matrix  # noqa: E402


def main() -> int:
    t0 = time.perf_counter()
    matrix = run_matrix(render_scene(), Path(tempfile.mkdtemp(prefix="covillm-faults-")))
    print(markdown(matrix))
    failing = sum(1 for _, bad in matrix.values() if bad)
    took = time.perf_counter() - t0
    print(f"\n{len(matrix)} cells, {failing} failing, {took:.1f} s", file=sys.stderr)
    return 1 if failing else 0


if __name__ == "__main__":
    sys.exit(main())
