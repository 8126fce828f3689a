"""At which camera heights does localization still find each part? (the paper's height figure)

For each catalog part, alone on the twin's table (staged from a seed), a D435 looks straight down
from heights ``h`` above the surface, its optical axis offset from the part by a random few cm.
Each trial is the real pipeline: a burst of simulated raw frames through the librealsense chain
(:func:`~covillm.perception.capture.capture`), then
:func:`~covillm.perception.localize.localize` with the cell's settings. A trial succeeds when

* exactly one detection is reported (no false detections), and it is the part (its centroid
  within ``match_radius`` of the part's top-face centre in xy), and
* its base-frame position is within ``tol_m`` of the true top-face centre in xy and in z.

What bounds the range: near the camera, depths under the D435's min-Z (≈ 0.15 m) are not
measured, so a 50 mm pin vanishes below ≈ 0.2 m; far away, a part's image shrinks as 1/h (area
as 1/h²) until it falls under ``A_min``, and the depth noise grows as h², until the part's height
no longer clears ``h_m`` reliably. Larger parts therefore tolerate higher cameras.

:func:`run_study` returns one :class:`Trial` per (part, seed, height); :func:`write_csv` and
:func:`plot_study` write the table and the figure.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from covillm.camera.base import CameraError
from covillm.catalog import Part, load_catalog
from covillm.config import CellConfig
from covillm.errors import InputError
from covillm.geometry.transforms import invert, make_T, transform_point
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain
from covillm.perception.errors import PerceptionError
from covillm.perception.localize import localize
from covillm.twin.cell import camera_intrinsics
from covillm.twin.depth_sensor import SimulatedD435
from covillm.twin.scene import build_scene

DEFAULT_HEIGHTS_M = tuple(round(0.20 + 0.05 * k, 3) for k in range(13))  # 200 … 800 mm
CATEGORY_ORDER = ("gear", "circular pin", "rectangular pin")
SIZE_ORDER = ("big", "medium", "small")
R_DOWN = np.diag([1.0, -1.0, -1.0])
"""Optical frame looking straight down, image x along base x."""


@dataclass(frozen=True)
class Trial:
    """One localization attempt: a part, a seed, a camera height and what came of it."""

    part: str
    category: str
    size: str
    height_mm: float
    seed: int
    detections: int
    found: bool
    xy_err_mm: float
    z_err_mm: float
    false_detections: int
    success: bool
    reason: str


def ordered_parts(names: Sequence[str] | None = None) -> list[Part]:
    """Catalog parts by category, then larger to smaller (the figure's row order)."""
    catalog = load_catalog()
    if names is None:
        chosen = list(catalog.parts)
    else:
        chosen = []
        for name in names:
            try:
                chosen.append(catalog.get(name))
            except KeyError:
                raise InputError(
                    f"unknown part {name!r}; known: {', '.join(catalog.names())}"
                ) from None
    return sorted(
        dict.fromkeys(chosen),
        key=lambda p: (CATEGORY_ORDER.index(p.category), SIZE_ORDER.index(p.size)),
    )


def _evaluate(
    part: Part,
    height: float,
    seed: int,
    truth: NDArray[np.float64],
    bases: list[tuple[float, float, float] | None],
    tol_m: float,
    match_radius_m: float,
) -> Trial:
    def trial(n: int, found: bool, xy: float, z: float, false: int, reason: str) -> Trial:
        return Trial(part.name, part.category, part.size, round(height * 1000, 1), seed,
                     n, found, xy, z, false, reason == "ok", reason)  # fmt: skip

    pts = np.array([b for b in bases if b is not None], dtype=float).reshape(-1, 3)
    if len(pts) == 0:
        return trial(0, False, float("nan"), float("nan"), 0, "nothing detected")
    d_xy = np.linalg.norm(pts[:, :2] - truth[:2], axis=1)
    j = int(np.argmin(d_xy))
    found = bool(d_xy[j] <= match_radius_m)
    xy_err, z_err = float(d_xy[j]), abs(float(pts[j, 2] - truth[2]))
    false = len(pts) - (1 if found else 0)
    reasons = []
    if not found:
        reasons.append("part not detected")
    elif xy_err > tol_m or z_err > tol_m:
        reasons.append("position off")
    if false:
        reasons.append(f"{false} false detection(s)")
    return trial(len(pts), found, round(xy_err * 1000, 3), round(z_err * 1000, 3), false,
                 "; ".join(reasons) or "ok")  # fmt: skip


def run_study(
    config: CellConfig | None = None,
    heights_m: Sequence[float] = DEFAULT_HEIGHTS_M,
    parts: Sequence[str] | None = None,
    seeds: Sequence[int] = (0,),
    offset_m: float = 0.04,
    tol_m: float = 0.003,
    match_radius_m: float = 0.015,
    on_trial: Callable[[Trial], None] | None = None,
) -> list[Trial]:
    """Localize each part alone at every height, for every seed; one :class:`Trial` each."""
    config = config or CellConfig()
    if not heights_m:
        raise InputError("the study needs at least one camera height")
    if any(not 0.05 < h <= 3.0 for h in heights_m):
        raise InputError(f"camera heights must lie in (0.05, 3] m, got {list(heights_m)}")
    T_fc = config.extrinsic.T_flange_camera
    chain = FilterChain.from_settings(config.filters)
    intrinsics = camera_intrinsics(config)
    surface_z = config.robot.surface_z
    trials: list[Trial] = []
    for k, part in enumerate(ordered_parts(parts)):
        for seed in seeds:
            scene = build_scene([part.name], seed, config)
            T_part = scene.part_pose(part.name)
            truth = transform_point(T_part, np.array([0.0, 0.0, part.standing_height]))
            rng = np.random.default_rng([seed, k])
            centre = truth[:2] + rng.uniform(-offset_m, offset_m, size=2)
            sensor = SimulatedD435(
                scene.model, scene.data, intrinsics=intrinsics, seed=int(rng.integers(2**31))
            )
            try:
                with sensor:
                    for h in heights_m:
                        T_base_camera = make_T(R_DOWN, [centre[0], centre[1], surface_z + h])
                        sensor.hold_at(T_base_camera)
                        T_base_flange = T_base_camera @ invert(T_fc)
                        try:
                            frame = capture(sensor, chain, config.camera.burst, T_base_flange)
                            loc = localize(frame, config.localization, T_fc)
                            bases = [d.base_m for d in loc.detections]
                        except (PerceptionError, CameraError) as exc:
                            trial = Trial(
                                part.name, part.category, part.size, round(h * 1000, 1), seed,
                                0, False, float("nan"), float("nan"), 0, False,
                                f"localization failed: {exc}",
                            )  # fmt: skip
                        else:
                            trial = _evaluate(part, h, seed, truth, bases, tol_m, match_radius_m)
                        trials.append(trial)
                        if on_trial is not None:
                            on_trial(trial)
            finally:
                sensor.close()
    return trials


def write_csv(trials: Sequence[Trial], path: str | Path) -> Path:
    """One row per trial, columns as :class:`Trial`'s fields."""
    path = Path(path)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[f.name for f in fields(Trial)])
        writer.writeheader()
        for t in trials:
            writer.writerow(asdict(t))
    return path


def success_table(trials: Sequence[Trial]) -> dict[str, dict[float, float]]:
    """Success rate per part (figure order) and height in mm."""
    table: dict[str, dict[float, list[bool]]] = {}
    for t in trials:
        table.setdefault(t.part, {}).setdefault(t.height_mm, []).append(t.success)
    order = [p.name for p in ordered_parts(list(table))]
    return {name: {h: float(np.mean(v)) for h, v in sorted(table[name].items())} for name in order}


def valid_range(rates: dict[float, float]) -> tuple[float, float] | None:
    """Lowest and highest height (mm) of the longest run of heights where every trial passed."""
    best: tuple[float, float] | None = None
    run: list[float] = []
    for h, rate in [*sorted(rates.items()), (float("inf"), 0.0)]:
        if rate >= 1.0:
            run.append(h)
            continue
        if run and (best is None or run[-1] - run[0] > best[1] - best[0]):
            best = (run[0], run[-1])
        run = []
    return best


def plot_study(trials: Sequence[Trial], path: str | Path) -> Path:
    """Heights at which each part is localized: rows by category, larger to smaller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = success_table(trials)
    catalog = load_catalog()
    names = list(table)
    colours = {"gear": "tab:orange", "circular pin": "tab:blue", "rectangular pin": "tab:green"}
    fig, ax = plt.subplots(figsize=(9.0, 0.45 * len(names) + 1.6))
    steps = sorted({h for rates in table.values() for h in rates})
    step = min(np.diff(steps)) if len(steps) > 1 else 50.0
    for row, name in enumerate(names):
        y = len(names) - 1 - row
        part = catalog.get(name)
        colour = colours[part.category]
        span = valid_range(table[name])
        if span is not None:
            ax.barh(y, span[1] - span[0] + step * 0.6, left=span[0] - step * 0.3, height=0.5,
                    color=colour, alpha=0.35)  # fmt: skip
        for h, rate in table[name].items():
            ax.scatter(h, y, s=40, marker="s", color=colour if rate > 0 else "lightgrey",
                       alpha=max(rate, 0.25), edgecolors="k", linewidths=0.3)  # fmt: skip
    ax.set_yticks(range(len(names)), [n for n in reversed(names)])
    ax.set_xlabel("camera height above the surface (mm)")
    ax.set_title("Camera heights at which localization succeeds (twin, all seeds)")
    ax.grid(axis="x", alpha=0.3)
    handles = [
        plt.Line2D([], [], marker="s", ls="", color=c, label=cat) for cat, c in colours.items()
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
