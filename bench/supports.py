"""Supports, touching parts and the memory of components, in the twin.

    .venv/bin/python bench/supports.py [--seeds 20] [--first-seed 0]
        [--kinds platform,tray,touching] [--memory] [--json docs/bench/supports.json]
        [--cache DIR]

Every seed builds a fresh twin scene of the nine catalog parts (:mod:`covillm.twin.supports`),
moves the arm to the scan pose, takes an 8-frame burst through the librealsense filter chain and
localizes it with the default configuration. A detection *finds* a part when it is the nearest,
within 15 mm in the base frame, to the part's top-face centre (one detection per part).

- platform / tray: parts found (on the support and beside it), false detections (matched to no
  part), of them the detections on a support's footprint, and whether the support was found;
- touching: pairs separated (both parts of the pair found, each by its own detection), with and
  without the shape split (``shape_split=false``), and splits (an unmatched detection within
  a part's footprint radius + 5 mm of its centre); pairs are counted as staged, and again among
  those that still touch once the twin has settled (:func:`still_touching`: a settling gear can
  push a tall pin over, and a lying 8 mm pin is no higher than ``h_m``);
- ``--cache DIR``: each seed's rendered, filtered frame (and its ground truth) is kept in
  ``DIR`` and reused, so that dev work re-localizes without the twin (pickles: dev use only);
- ``--memory``: the memory of components on the same seeds (``bench/memory.py``: top-1
  suggestions on fresh nine-part layouts after one named run per product, parts never named,
  and the operator's words on a repeat product).
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import track
from rich.table import Table

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT / "src", ROOT, ROOT / "bench"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from covillm.camera.base import DepthFrame  # noqa: E402
from covillm.catalog import load_catalog  # noqa: E402
from covillm.cell.simulated_operator import match_truth  # noqa: E402
from covillm.config import CellConfig  # noqa: E402
from covillm.perception.capture import capture  # noqa: E402
from covillm.perception.denoise import FilterChain  # noqa: E402
from covillm.perception.localize import Localization, localize  # noqa: E402
from covillm.robot.skills import go_to_scan_pose  # noqa: E402
from covillm.twin.cell import TwinCell  # noqa: E402
from covillm.twin.supports import SceneKind, SupportScene, support_scene  # noqa: E402

MATCH_M = 0.015


def scan_frame(cell: TwinCell, config: CellConfig) -> DepthFrame:
    """The filtered burst at the scan pose."""
    cell.robot.connect()
    go_to_scan_pose(cell.robot, config)
    T = cell.robot.flange_pose()
    with cell.camera:
        return capture(cell.camera, FilterChain.from_settings(config.filters),
                       config.camera.burst, T)


def scan(cell: TwinCell, config: CellConfig) -> Localization:
    frame = scan_frame(cell, config)
    return localize(frame, config.localization, config.extrinsic.T_flange_camera)


def truth_of(cell: TwinCell) -> list[tuple[str, tuple[float, float, float]]]:
    return [(t.name, t.top_center) for t in cell.ground_truth()]


def _in_contour(pixel: tuple[float, float], contour: np.ndarray) -> bool:
    import cv2

    c = contour.reshape(-1, 1, 2).astype(np.int32)
    return cv2.pointPolygonTest(c, (float(pixel[0]), float(pixel[1])), False) >= 0


@dataclass
class Staged:
    """One rendered seed: the filtered frame and what the twin knows about it."""

    kind: SceneKind
    seed: int
    frame: DepthFrame
    truth: list[tuple[str, tuple[float, float, float]]]
    scene: SupportScene
    still: list[bool]
    """Per touching pair, whether it still touches once settled (:func:`still_touching`)."""


def stage(kind: SceneKind, seed: int, config: CellConfig, cache: Path | None) -> Staged:
    """Render seed ``seed`` of ``kind`` (or load it from ``cache``, where it is kept: the
    frame is the twin's, localization runs again on it)."""
    path = None if cache is None else cache / f"{kind}_{seed}.pkl"
    if path is not None and path.exists():
        with path.open("rb") as f:
            staged: Staged = pickle.load(f)
        return staged
    scene = support_scene(kind, seed, config=config)
    with TwinCell(config, scene.parts, seed, scene=scene.build(seed, config)) as cell:
        frame = scan_frame(cell, config)
        truth = truth_of(cell)
        still = [still_touching(cell, a, b) for a, b in scene.touching]
    staged = Staged(kind, seed, frame, truth, scene, still)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("wb") as f:
            pickle.dump(staged, f)
    return staged


def support_seed(staged: Staged, config: CellConfig) -> dict[str, object]:
    scene, kind, seed, truth = staged.scene, staged.kind, staged.seed, staged.truth
    loc = localize(staged.frame, config.localization, config.extrinsic.T_flange_camera)
    data = loc.to_file()
    labels = match_truth(data, truth, MATCH_M)
    found = set(labels.values())
    false_ids = [d.id for d in data.detections if d.id not in labels]
    on_support = [
        i for i in false_ids
        if any(_in_contour(loc.detections[i - 1].pixel, s.contour) for s in loc.supports)
    ]
    out: dict[str, object] = {
        "kind": kind, "seed": seed, "parts": len(truth), "found": len(found),
        "missed": sorted(set(scene.parts) - found), "false": len(false_ids),
        "false_on_support": len(on_support),
        "supports": [s.kind for s in loc.supports],
    }
    if scene.support is not None:
        out["support_height_mm"] = round(scene.support.height * 1000, 1)
        out["support_tilt_deg"] = round(float(np.degrees(scene.support.tilt)), 2)
        out["on_support"] = sorted(scene.on_support)
        out["found_on_support"] = len(found & scene.on_support)
    return out


def touching_seed(staged: Staged, config: CellConfig) -> dict[str, object]:
    """Both configurations (shape split on and off) localize the same frame."""
    scene, seed, truth, still = staged.scene, staged.seed, staged.truth, staged.still
    catalog = load_catalog()
    result: dict[str, object] = {"kind": "touching", "seed": seed, "pairs": len(scene.touching),
                                 "still_touching": sum(still)}
    off = config.model_copy(deep=True)
    off.localization.shape_split = False
    for name, cfg in (("shape", config), ("no_shape", off)):
        loc = localize(staged.frame, cfg.localization, cfg.extrinsic.T_flange_camera)
        data = loc.to_file()
        labels = match_truth(data, truth, MATCH_M)
        found = set(labels.values())
        both = [a in found and b in found for a, b in scene.touching]
        splits = 0
        for d in data.detections:
            if d.id in labels or d.base_m is None:
                continue
            for part, pos in truth:
                r = max(catalog.get(part).footprint) / 2 + 0.005
                if np.hypot(d.base_m[0] - pos[0], d.base_m[1] - pos[1]) < r:
                    splits += 1
                    break
        result[name] = {"separated": sum(both), "found": len(found), "splits": splits,
                        "separated_still_touching": sum(
                            x and t for x, t in zip(both, still, strict=True)),
                        "false": sum(d.id not in labels for d in data.detections)}
    return result


def still_touching(cell: TwinCell, a: str, b: str) -> bool:
    """Whether a staged pair still touches once the twin has settled: both parts upright (their
    axis within 15° of the vertical) and their centres no farther apart than their outer radii
    and 2 mm (a gear may push a pin over, or the two drift apart, while they settle)."""
    catalog = load_catalog()
    centres = []
    for name in (a, b):
        T = cell.scene.part_pose(name)
        if T[2, 2] < np.cos(np.radians(15.0)):
            return False
        centres.append(T[:2, 3])
    reach = sum(max(catalog.get(n).footprint) / 2 for n in (a, b))
    return bool(np.hypot(*(centres[0] - centres[1])) <= reach + 0.002)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--kinds", default="platform,tray,touching")
    ap.add_argument("--memory", action="store_true")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--cache", type=Path, default=None,
                    help="keep each seed's rendered frame here and reuse it (dev work: "
                         "localization runs again, the twin does not)")
    args = ap.parse_args()
    config = CellConfig()
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    console = Console()
    results: dict[str, object] = {"seeds": seeds}
    t0 = time.perf_counter()
    for kind in [k for k in args.kinds.split(",") if k]:
        rows = []
        for seed in track(seeds, description=kind):
            staged = stage(kind, seed, config, args.cache)  # type: ignore[arg-type]
            rows.append(touching_seed(staged, config) if kind == "touching"
                        else support_seed(staged, config))
        results[kind] = rows
        table = Table(title=f"{kind}: {len(rows)} seeds")
        if kind == "touching":
            for col in ("split", "pairs separated", "seeds all separated",
                        "of pairs still touching", "found", "splits", "false"):
                table.add_column(col)
            still = sum(int(row["still_touching"]) for row in rows)  # type: ignore[call-overload]
            for name in ("shape", "no_shape"):
                r = [row[name] for row in rows]  # type: ignore[index]
                pairs = sum(int(row["pairs"]) for row in rows)  # type: ignore[arg-type]
                whole = sum(x["separated"] == row["pairs"] for x, row in zip(r, rows, strict=True))
                table.add_row(
                    "shape + steps" if name == "shape" else "steps only",
                    f"{sum(x['separated'] for x in r)}/{pairs}",
                    f"{whole}/{len(rows)}",
                    f"{sum(x['separated_still_touching'] for x in r)}/{still}",
                    f"{sum(x['found'] for x in r)}/{9 * len(rows)}",
                    str(sum(x["splits"] for x in r)), str(sum(x["false"] for x in r)))
        else:
            for col in ("parts found", "on support found", "seeds all found", "false",
                        "on the support", "support found"):
                table.add_column(col)
            table.add_row(
                f"{sum(r['found'] for r in rows)}/{sum(r['parts'] for r in rows)}",
                f"{sum(r['found_on_support'] for r in rows)}/"
                f"{sum(len(r['on_support']) for r in rows)}",
                f"{sum(r['found'] == r['parts'] for r in rows)}/{len(rows)}",
                str(sum(r["false"] for r in rows)), str(sum(r["false_on_support"] for r in rows)),
                f"{sum(bool(r['supports']) for r in rows)}/{len(rows)}")
            misses = [(r["seed"], r["missed"]) for r in rows if r["missed"]]
            if misses:
                console.print(f"  {kind} misses: {misses}")
        console.print(table)
    if args.memory:  # bench/memory.py: the memory of components, on the same seeds
        from memory import memory_bench, print_results, words_bench

        tmp = ROOT / "runs" / "bench-memory"
        tmp.mkdir(parents=True, exist_ok=True)
        mem = memory_bench(seeds, config, tmp)
        words = words_bench(args.first_seed, config, tmp)
        results["memory"], results["words"] = mem, words
        print_results(console, mem, words)
    console.print(f"total {time.perf_counter() - t0:.0f} s")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
