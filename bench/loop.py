"""Compute time per stage of the assembly loop for a 4-part product (Case 3), in the twin.

Usage: ``.venv/bin/python bench/loop.py [--case 3 --product 1] [--repeats 5]``

For each repeat a new layout is staged and the loop runs up to the plan (scan pose, burst
capture through the librealsense filters, localization, operator words, planning); robot motion
and physics are reported separately. ``compute`` = capture + localize + plan, i.e. everything the
loop itself spends except moving the arm. The twin's capture includes rendering the simulated
frames (``render`` below), which on the real cell the D435 does. Target: compute < 1 s.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from rich.console import Console

from covillm.cell.loop import AssemblyLoop, Cell
from covillm.cell.records import RunRecord
from covillm.cell.simulated_operator import SimulatedOperator
from covillm.config import CellConfig
from covillm.planning.planner import make_planner
from covillm.products import get_product
from covillm.twin.cell import TwinCell

TARGET_S = 1.0


class _TimedRender:
    """Accumulates the time the simulated sensor spends producing frames."""

    def __init__(self) -> None:
        self.total = 0.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", type=int, default=3)
    ap.add_argument("--product", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--planner", default="rules")
    args = ap.parse_args()

    prod = get_product(args.case, args.product)
    cfg = CellConfig()
    planner = make_planner(args.planner, cfg.planner)
    stages: dict[str, list[float]] = {}
    runs = Path(tempfile.mkdtemp(prefix="covillm-bench-loop-"))
    for k in range(args.repeats):
        seed = 500 + k
        with TwinCell(cfg, prod.parts, seed) as twin:
            twin.robot.connect()
            sensor = twin.camera
            render = _TimedRender()
            original = sensor.read

            def timed_read(original=original, render=render):  # type: ignore[no-untyped-def]
                t0 = time.perf_counter()
                frame = original()
                render.total += time.perf_counter() - t0
                return frame

            sensor.read = timed_read  # type: ignore[method-assign]
            truth = [(t.name, t.top_center) for t in twin.ground_truth()]

            class PlanOnly(SimulatedOperator):
                def approve(self, plan: object) -> bool:
                    return False

            op = PlanOnly(lambda truth=truth: truth, prod.parts, random.Random(seed))
            record = RunRecord.create(runs, kind="bench-loop", product=prod.label, seed=seed)
            cell = Cell(camera=sensor, robot=twin.robot, slot_pose=twin.scene.slot_pose)
            loop = AssemblyLoop(cell, planner, op, cfg, record, Console(quiet=True))
            result = loop.run()
            if result.plan is None:
                print(f"seed {seed}: no plan ({result.status}: {result.message})", file=sys.stderr)
                return 1
            t = result.timings
            stages.setdefault("scan (motion)", []).append(t["scan"])
            stages.setdefault("render (twin only)", []).append(render.total)
            stages.setdefault("capture", []).append(t["capture"])
            stages.setdefault("capture - render", []).append(t["capture"] - render.total)
            stages.setdefault("localize", []).append(t["localize"])
            stages.setdefault("plan", []).append(t["plan"])
            stages.setdefault("compute (capture+localize+plan)", []).append(
                t["capture"] + t["localize"] + t["plan"]
            )
            stages.setdefault("compute without render", []).append(
                t["capture"] - render.total + t["localize"] + t["plan"]
            )
    print(f"loop stages for {prod.label} ({len(prod.parts)} parts), {args.repeats} layouts, "
          f"planner {args.planner}, burst {cfg.camera.burst}")
    print(f"{'stage':<34}{'median ms':>12}{'max ms':>12}")
    for name, values in stages.items():
        print(f"{name:<34}{statistics.median(values) * 1000:12.1f}{max(values) * 1000:12.1f}")
    compute = statistics.median(stages["compute without render"])
    print(f"compute without render (what the loop adds on the real cell): {compute * 1000:.0f} ms "
          f"= {compute / TARGET_S:.2f} x the {TARGET_S * 1000:.0f} ms target")
    with_render = statistics.median(stages["compute (capture+localize+plan)"])
    print(f"compute including the twin's rendering: {with_render * 1000:.0f} ms "
          f"= {with_render / TARGET_S:.2f} x target")
    return 0


if __name__ == "__main__":
    sys.exit(main())
