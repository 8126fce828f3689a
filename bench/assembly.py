"""Twin assembly benchmark: pick every part from the staging area and insert it into its slot.

For each seed, one scene stages the chosen parts at random positions (``build_scene``); the twin
arm goes to the scan pose, then picks each part in catalog order at its simulated position (plus
optional Gaussian noise, a stand-in for localization error) and inserts it. Success is judged from
the physics (``part_in_slot``) after the gripper has left and the cell has settled 0.3 s.
Prints per part: successes / trials, rate, mean lateral error of the successes, and the physics
real-time factor (simulated seconds / wall seconds spent stepping).

    python bench/assembly.py --seeds 20
    python bench/assembly.py --seeds 5 --parts "big gear,small circular pin" --noise-mm 0.2
    python bench/assembly.py --seeds 2 --friction-only
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict

import numpy as np

from covillm.catalog import load_catalog
from covillm.config import CellConfig
from covillm.errors import CovillmError
from covillm.robot import skills
from covillm.twin.arm import TwinArm
from covillm.twin.scene import build_scene
from covillm.twin.success import part_in_slot, slot_error


def run(seeds: int, parts: list[str], noise_mm: float, first_seed: int,
        friction_only: bool = False) -> int:
    config = CellConfig()
    catalog = load_catalog()
    names = [catalog.get(p).name for p in parts]
    wins: dict[str, int] = defaultdict(int)
    lateral: dict[str, list[float]] = defaultdict(list)
    failures: list[str] = []
    sim = wall = 0.0
    t_start = time.perf_counter()
    for seed in range(first_seed, first_seed + seeds):
        rng = np.random.default_rng(10_000 + seed)
        scene = build_scene(names, seed, config)
        arm = TwinArm(scene, config, weld_grasp=not friction_only)
        arm.connect()
        skills.go_to_scan_pose(arm, config)
        for name in names:
            part = catalog.get(name)
            xy = scene.part_pose(name)[:2, 3] + rng.normal(0.0, noise_mm / 1000.0, 2)
            try:
                skills.pick(arm, [xy[0], xy[1], 0.0], part, config)
                skills.place(arm, scene.slot_pose(part.slot), part, config)
                arm.wait(0.3)
            except CovillmError as exc:
                failures.append(f"seed {seed} {name}: {exc}")
                arm.set_gripper(0.084)
                continue
            if part_in_slot(scene, name):
                wins[name] += 1
                lateral[name].append(slot_error(scene, name).lateral)
            else:
                e = slot_error(scene, name)
                failures.append(
                    f"seed {seed} {name}: lateral {e.lateral * 1e3:.2f} mm, depth "
                    f"{e.depth * 1e3:.2f} mm, tilt {np.degrees(e.tilt):.1f}°"
                )
        sim += arm.sim_time
        wall += arm.wall_time
        print(f"seed {seed}: {sum(part_in_slot(scene, n) for n in names)}/{len(names)} seated, "
              f"sim {arm.sim_time:.1f} s, real-time factor {arm.sim_time / arm.wall_time:.1f}",
              flush=True)
    total = time.perf_counter() - t_start
    print()
    print(f"Twin assembly: {seeds} seeds, pick noise σ = {noise_mm} mm per axis, "
          f"speed cap {config.robot.speed_max} m/s, grasp "
          f"{'friction only' if friction_only else 'friction + attach rule'}")
    print(f"{'part':<24} {'success':>9} {'rate':>7} {'lateral mm':>11}")
    for name in names:
        lat = f"{np.mean(lateral[name]) * 1e3:.3f}" if lateral[name] else "-"
        print(f"{name:<24} {wins[name]:>4}/{seeds:<4} {wins[name] / seeds:>7.1%} {lat:>11}")
    n_all = seeds * len(names)
    n_win = sum(wins.values())
    print(f"{'all':<24} {n_win:>4}/{n_all:<4} {n_win / n_all:>7.1%}")
    print(f"physics: {sim:.0f} s simulated in {wall:.0f} s of stepping, real-time factor "
          f"{sim / wall:.1f} (whole run {total:.0f} s wall)")
    for line in failures:
        print("FAIL", line)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="scenes per part (default 20)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--parts", default=None, help="comma-separated part names (default: all nine)")
    ap.add_argument("--noise-mm", type=float, default=0.0,
                    help="σ of Gaussian noise added to each pick position (mm per axis)")
    ap.add_argument("--friction-only", action="store_true",
                    help="hold parts by pad friction alone (no attach rule)")
    args = ap.parse_args(argv)
    names = (args.parts.split(",") if args.parts else load_catalog().names())
    try:
        names = [load_catalog().get(n.strip()).name for n in names]
    except KeyError as exc:
        print(f"error: unknown part {exc}", file=sys.stderr)
        return 2
    if args.seeds < 1:
        print("error: --seeds must be at least 1", file=sys.stderr)
        return 2
    return run(args.seeds, names, args.noise_mm, args.first_seed, args.friction_only)


if __name__ == "__main__":
    sys.exit(main())
