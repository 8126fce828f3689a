"""``covillm twin`` (one scan of the MuJoCo cell, to disk), ``covillm study camera-height``.

Both are thin: the twin command builds a :class:`~covillm.twin.cell.TwinCell` and calls
:func:`~covillm.twin.cell.write_scan`; the study calls
:func:`~covillm.studies.camera_height.run_study` and writes its CSV and figure.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from covillm.cli.app import app
from covillm.config import load_config
from covillm.errors import InputError

study_app = typer.Typer(
    help="Studies on the twin that reproduce the paper's figures.", no_args_is_help=True
)
app.add_typer(study_app, name="study")

_TWIN_HELP = """Stage parts in the MuJoCo twin, scan them from the scan pose, write DIR/.

Files: depth.png (raw 16-bit depth, 1 unit = 1 mm, the burst's last frame), intrinsics.json,
flange_pose.json (4x4 T_base_flange in metres), truth.json (each part's top-face centre in the
robot base frame), scan.db3 (the raw burst as a librealsense recording). Compare with:

  covillm localize --image DIR/depth.png --intrinsics DIR/intrinsics.json
  --flange-pose DIR/flange_pose.json --out X

Parts: --parts "small gear,big circular pin" (catalog names or synonyms), or a product of the
paper's Table 1 with --case C --product P; default: all nine parts.
"""


def resolve_parts(parts: str | None, case: int | None, product: int | None) -> list[str]:
    """Part names from ``--parts`` or ``--case/--product`` (Table 1); all nine if neither."""
    from covillm.catalog import load_catalog
    from covillm.products import get_product

    catalog = load_catalog()
    if (case is None) != (product is None):
        raise InputError("--case and --product go together (e.g. --case 2 --product 1)")
    if parts is not None and case is not None:
        raise InputError("give either --parts or --case/--product, not both")
    if case is not None and product is not None:
        return list(get_product(case, product).parts)
    if parts is None:
        return catalog.names()
    names = [p.strip() for p in parts.split(",") if p.strip()]
    if not names:
        raise InputError("--parts is empty; give comma-separated part names")
    out = []
    for name in names:
        try:
            out.append(catalog.get(name).name)
        except KeyError:
            raise InputError(
                f"unknown part {name!r}; known: {', '.join(catalog.names())}"
            ) from None
    return out


@app.command("twin", help=_TWIN_HELP)
def twin(
    out: Annotated[Path, typer.Option("--out", help="Output folder (created if missing).")],
    seed: Annotated[int, typer.Option("--seed", help="Staging and sensor-noise seed.")] = 0,
    parts: Annotated[
        str | None, typer.Option("--parts", help="Comma-separated part names.")
    ] = None,
    case: Annotated[int | None, typer.Option("--case", help="Table 1 case (1-3).")] = None,
    product: Annotated[
        int | None, typer.Option("--product", help="Product of the case (1-3).")
    ] = None,
    config: Annotated[
        Path | None, typer.Option("--config", help="Cell TOML (defaults: the paper's setup).")
    ] = None,
    burst: Annotated[
        int | None, typer.Option("--burst", help="Raw frames to record (default: config's).")
    ] = None,
) -> None:
    from rich.console import Console
    from rich.table import Table

    from covillm.twin.cell import TwinCell, write_scan

    names = resolve_parts(parts, case, product)
    cell_config = load_config(config)
    with TwinCell(cell_config, names, seed) as cell:
        paths = write_scan(cell, out, burst)
        truth = cell.ground_truth()
    table = Table(title=f"twin scan, seed {seed}: parts in the base frame (top-face centre)")
    for col in ("part", "x (mm)", "y (mm)", "z (mm)"):
        table.add_column(col, justify="left" if col == "part" else "right")
    for t in truth:
        table.add_row(t.name, *(f"{v * 1000:.1f}" for v in t.top_center))
    console = Console()
    console.print(table)
    console.print("wrote " + ", ".join(str(p) for p in paths.values()))


def parse_heights(text: str) -> list[float]:
    """``"200:800:50"`` (start:stop:step, inclusive, mm) or ``"200,400,600"`` → metres."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if step <= 0 or stop < start:
                raise ValueError
            n = round((stop - start) / step) + 1
            return [round((start + k * step) / 1000.0, 4) for k in range(n)]
        return [float(v) / 1000.0 for v in text.split(",") if v.strip()]
    except ValueError:
        raise InputError(
            f"--heights {text!r}: give start:stop:step or a comma list, in mm (e.g. 200:800:50)"
        ) from None


@study_app.command("camera-height")
def camera_height(
    out: Annotated[
        Path, typer.Option("--out", help="Output folder for camera_height.csv and .png.")
    ] = Path("camera_height"),
    heights: Annotated[
        str, typer.Option("--heights", help="Camera heights in mm: start:stop:step or a list.")
    ] = "200:800:50",
    seeds: Annotated[int, typer.Option("--seeds", help="Seeds per part and height.")] = 1,
    parts: Annotated[
        str | None, typer.Option("--parts", help="Comma-separated parts (default: all nine).")
    ] = None,
    surface: Annotated[
        str,
        typer.Option(
            "--surface",
            help="Background model: 'mode' (the paper's histogram mode d_s, fast), 'plane' "
            "(RANSAC plane), or 'config' (whatever the config says).",
        ),
    ] = "mode",
    tolerance_mm: Annotated[
        float, typer.Option("--tolerance", help="Allowed base-frame error in xy and z (mm).")
    ] = 3.0,
    config: Annotated[Path | None, typer.Option("--config", help="Cell TOML.")] = None,
) -> None:
    """Sweep the camera height over each catalog part on the twin; write a CSV and a figure.

    A trial succeeds when the part is the only detection and its base-frame position is within
    the tolerance of the truth in xy and z.

    The default (13 heights x 9 parts x 1 seed, 117 trials) takes 1-2 minutes on 2 cores.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn
    from rich.table import Table

    from covillm.studies.camera_height import (
        ordered_parts,
        plot_study,
        run_study,
        success_table,
        valid_range,
        write_csv,
    )

    if seeds < 1:
        raise InputError(f"--seeds must be at least 1, got {seeds}")
    if surface not in ("mode", "plane", "config"):
        raise InputError(f"--surface must be mode, plane or config, got {surface!r}")
    if tolerance_mm <= 0:
        raise InputError(f"--tolerance must be positive, got {tolerance_mm}")
    cell_config = load_config(config)
    if surface != "config":
        loc = cell_config.localization.model_copy(update={"surface": surface})
        cell_config = cell_config.model_copy(update={"localization": loc})
    hs = parse_heights(heights)
    names = None if parts is None else [p.strip() for p in parts.split(",") if p.strip()]
    chosen = ordered_parts(names)
    out.mkdir(parents=True, exist_ok=True)
    total = len(chosen) * seeds * len(hs)
    with Progress(
        "[progress.description]{task.description}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    ) as progress:
        task = progress.add_task("camera-height study", total=total)

        def _tick(trial: object) -> None:
            progress.update(task, advance=1, description=f"{getattr(trial, 'part', '')}")

        trials = run_study(
            cell_config,
            heights_m=hs,
            parts=[p.name for p in chosen],
            seeds=range(seeds),
            tol_m=tolerance_mm / 1000.0,
            on_trial=_tick,
        )
    csv_path = write_csv(trials, out / "camera_height.csv")
    png_path = plot_study(trials, out / "camera_height.png")
    table = Table(title=f"camera heights where localization succeeds ({seeds} seed(s))")
    table.add_column("part")
    table.add_column("valid range (mm)", justify="right")
    table.add_column("succeeded at (mm)")
    for name, rates in success_table(trials).items():
        span = valid_range(rates)
        ok = [f"{h:.0f}" for h, r in rates.items() if r >= 1.0]
        table.add_row(name, "-" if span is None else f"{span[0]:.0f}-{span[1]:.0f}", " ".join(ok))
    console = Console()
    console.print(table)
    console.print(f"wrote {csv_path} and {png_path}")
