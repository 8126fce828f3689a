"""Hand-eye error in the twin against the number of poses and against image noise.

For each seed the twin's camera mount is off by that seed's offset (up to 5 mm and 2°). The arm
visits the first 20 poses of the plan around the target (the procedure of ``covillm calibrate
hand-eye``) and the clean colour render of each pose is kept. Then, without moving again:

* poses: the first k = 6, 9, 12, 15, 20 views, default image model (1 px blur, noise σ 2.5);
* noise: the first 15 views with noise σ = 0, 2.5, 5, 10 grey levels (blur 1 px), and blur
  2 px at σ 2.5.

``--recovery`` instead runs the whole ``covillm calibrate hand-eye --twin`` procedure for each
seed with 12 and with 15 poses, then ``covillm calibrate board --twin`` with the estimate, and
prints every method's error and the board pose error over the seeds.

Every cell is one calibration with all five OpenCV methods and the joint refinement; the error is
the estimate's distance from the twin's true ``T_flange_camera``. Prints median and max over the
seeds and writes a plot.

    python bench/calibration.py --seeds 5 --plot docs/img/calibration_bench.png
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import track
from rich.table import Table

from covillm.calibration.charuco import CALIBRATION_TARGET, detect
from covillm.calibration.handeye import Sample, calibrate, pose_error
from covillm.calibration.poses import plan_poses
from covillm.config import CellConfig
from covillm.errors import CovillmError
from covillm.geometry.transforms import invert, make_T, xyz_rpy_from_T
from covillm.robot.skills import go_to_scan_pose
from covillm.studies.calibration_twin import twin_cell
from covillm.twin.colour import ColourModel

COUNTS = (6, 9, 12, 15, 20)
NOISE = ((1.0, 0.0), (1.0, 2.5), (1.0, 5.0), (1.0, 10.0), (2.0, 2.5))


def capture(seed: int, n: int) -> tuple[list, object, np.ndarray, np.ndarray]:
    """(T_base_flange, clean RGB) per reached pose, colour intrinsics, T_depth_colour, truth."""
    cfg = CellConfig()
    with twin_cell(seed, cfg, colour_model=ColourModel(0.0, 0.0)) as twin:
        twin.robot.connect()
        go_to_scan_pose(twin.robot, cfg)
        frame = twin.camera.read_colour()
        first = detect(ColourModel().apply(frame.image, np.random.default_rng(0)),
                       frame.intrinsics)
        T_bb = twin.robot.flange_pose() @ cfg.extrinsic.T_flange_camera @ frame.T_depth_colour \
            @ first.T_camera_board
        T_center = T_bb @ make_T(np.diag([1.0, -1.0, -1.0]), CALIBRATION_TARGET.center)
        shots = []
        for T in plan_poses(T_center, cfg, n=n, seed=seed):
            twin.robot.move_to(T)
            shots.append((twin.robot.flange_pose(), twin.camera.read_colour().image))
        return shots, frame.intrinsics, frame.T_depth_colour, twin.T_flange_camera_truth


def solve(shots: list, K: object, T_dc: np.ndarray, truth: np.ndarray, k: int,
          model: ColourModel, seed: int) -> dict[str, tuple[float, float]]:
    rng = np.random.default_rng([seed, k, int(model.noise * 10), int(model.blur_px * 10)])
    samples = []
    for T_bf, clean in shots[:k]:
        try:
            samples.append(Sample(T_bf, detect(model.apply(clean, rng), K)))  # type: ignore[arg-type]
        except CovillmError:
            continue
    res = calibrate(samples, K)  # type: ignore[arg-type]
    out = {}
    for name, m in res.methods.items():
        if m.T_flange_camera is not None:
            out[name] = pose_error(m.T_flange_camera @ invert(T_dc), truth)
    out["kept"] = pose_error(res.T_flange_camera @ invert(T_dc), truth)
    return out


def _summary(rows: dict[str, list[dict[str, tuple[float, float]]]], title: str,
             console: Console) -> dict[str, dict[str, list[float]]]:
    names = list(next(iter(rows.values()))[0])
    table = Table(title=title)
    table.add_column("setting")
    for n in names:
        table.add_column(f"{n} mm / ° (median, max)")
    summary: dict[str, dict[str, list[float]]] = {}
    for setting, results in rows.items():
        cells = []
        summary[setting] = {}
        for n in names:
            mm = [r[n][0] for r in results if n in r]
            deg = [r[n][1] for r in results if n in r]
            summary[setting][n] = [float(np.median(mm)), float(np.max(mm)),
                                   float(np.median(deg)), float(np.max(deg))]
            cells.append(f"{np.median(mm):.2f}/{np.median(deg):.3f}  "
                         f"({np.max(mm):.2f}/{np.max(deg):.3f})")
        table.add_row(setting, *cells)
    console.print(table)
    return summary


def recovery(seeds: range, console: Console, out: Path | None,
             counts: tuple[int, ...] = (12, 15)) -> None:
    """The CLI procedure per seed (12 and 15 poses), every method's error, the board pose."""
    from covillm.studies.calibration_twin import twin_board, twin_hand_eye

    rows: list[dict[str, object]] = []
    for seed in track(list(seeds), description="seeds"):
        for n in counts:
            run, rec = twin_hand_eye(seed, n, CellConfig())
            cfg = CellConfig()
            cfg.extrinsic.translation, cfg.extrinsic.rpy = (
                tuple(v) for v in xyz_rpy_from_T(run.T_flange_camera))
            board = twin_board(seed, cfg) if n == max(counts) else None
            rows.append({"seed": seed, "poses": n, "used": rec["n_poses"], "kept": rec["method"],
                         "nominal": rec["nominal_error"], "error": rec["error"],
                         "methods": {k: m.get("error_vs_truth") for k, m in rec["methods"].items()},
                         "board": None if board is None else board["error"],
                         "reprojection_px": rec["reprojection_px"]})
    table = Table(title=f"hand-eye recovery in the twin, seeds {seeds.start}–{seeds.stop - 1}")
    names = list(rows[0]["methods"])  # type: ignore[arg-type]
    for c in ("poses", "nominal mm/°", *names, "board mm/°"):
        table.add_column(f"{c} (max)" if c in names else c)
    for n in counts:
        sel = [r for r in rows if r["poses"] == n]
        cells = []
        for name in names:
            e = [r["methods"][name] for r in sel]  # type: ignore[index]
            ok = [x for x in e if x is not None]
            cells.append(f"{max(x['mm'] for x in ok):.3f}/{max(x['deg'] for x in ok):.3f}"
                         + (f" ({len(e) - len(ok)} failed)" if len(ok) < len(e) else ""))
        nom = [r["nominal"] for r in sel]
        boards = [r["board"] for r in sel if r["board"] is not None]
        b = (f"{max(x['mm'] for x in boards):.3f}/{max(x['deg'] for x in boards):.3f}"  # type: ignore[index]
             if boards else "—")
        table.add_row(str(n), f"{min(x['mm'] for x in nom):.1f}–{max(x['mm'] for x in nom):.1f}/"  # type: ignore[index]
                      f"{min(x['deg'] for x in nom):.2f}–{max(x['deg'] for x in nom):.2f}",  # type: ignore[index]
                      *cells, b)
    console.print(table)
    kept = [r["error"] for r in rows]
    console.print(f"kept estimate over {len(rows)} runs: max {max(k['mm'] for k in kept):.3f} mm, "  # type: ignore[index]
                  f"{max(k['deg'] for k in kept):.3f}°")  # type: ignore[index]
    if out:
        out.write_text(json.dumps(rows, indent=1) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--first-seed", type=int, default=100)
    ap.add_argument("--plot", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--recovery", action="store_true", help="the CLI procedure per seed")
    ap.add_argument("--poses", default="12,15", help="--recovery: pose counts")
    a = ap.parse_args()
    console = Console()
    if a.recovery:
        counts = tuple(int(v) for v in a.poses.split(","))
        recovery(range(a.first_seed, a.first_seed + a.seeds), console, a.json, counts)
        return
    seeds = range(a.first_seed, a.first_seed + a.seeds)
    by_count: dict[str, list] = {str(k): [] for k in COUNTS}
    by_noise: dict[str, list] = {f"blur {b:g} px, noise {s:g}": [] for b, s in NOISE}
    t0 = time.perf_counter()
    for seed in track(list(seeds), description="seeds"):
        shots, K, T_dc, truth = capture(seed, max(COUNTS))
        for k in COUNTS:
            by_count[str(k)].append(solve(shots, K, T_dc, truth, k, ColourModel(), seed))
        for (b, s), key in zip(NOISE, by_noise, strict=True):
            by_noise[key].append(solve(shots, K, T_dc, truth, 15, ColourModel(b, s), seed))
    console.print(f"{a.seeds} seeds from {a.first_seed}, {time.perf_counter() - t0:.0f} s")
    s1 = _summary(by_count, "error vs number of poses (blur 1 px, noise 2.5)", console)
    s2 = _summary(by_noise, "error vs image noise (15 poses)", console)
    if a.json:
        a.json.write_text(json.dumps({"poses": s1, "noise": s2}, indent=1) + "\n")
    if a.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
        for name in s1[str(COUNTS[0])]:
            ax[0].plot(COUNTS, [s1[str(k)][name][0] for k in COUNTS], "o-", label=name)
        ax[0].axhline(1.0, color="k", ls="--", lw=0.8)
        ax[0].set_xlabel("poses")
        ax[0].set_ylabel("median translation error (mm)")
        ax[0].set_yscale("log")
        ax[0].legend(fontsize=7)
        ax[0].set_title(f"twin, {a.seeds} seeds")
        keys = list(s2)
        for name in s2[keys[0]]:
            ax[1].plot(range(len(keys)), [s2[k][name][0] for k in keys], "o-", label=name)
        ax[1].set_xticks(range(len(keys)), [k.replace(", ", "\n") for k in keys], fontsize=7)
        ax[1].axhline(1.0, color="k", ls="--", lw=0.8)
        ax[1].set_yscale("log")
        ax[1].set_title("15 poses")
        fig.tight_layout()
        a.plot.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(a.plot, dpi=80)
        console.print(f"plot: {a.plot}")


if __name__ == "__main__":
    main()
