"""``covillm bench``: the paper's Table 2 reproduced in the twin (:mod:`covillm.studies.table2`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from covillm.cli.app import app
from covillm.config import load_config
from covillm.errors import InputError


def _products(cases: str, products: str) -> list[object]:
    from covillm.products import get_product

    try:
        cs = [int(c) for c in cases.split(",") if c.strip()]
        ps = [int(p) for p in products.split(",") if p.strip()]
    except ValueError:
        raise InputError(
            "--cases and --products take comma-separated numbers, e.g. 1,2,3"
        ) from None
    return [get_product(c, p) for c in cs for p in ps]


@app.command("bench")
def bench(
    trials: Annotated[int, typer.Option("--trials", min=1, help="Trials per product.")] = 3,
    cases: Annotated[str, typer.Option("--cases", help="Cases to run, e.g. 1,2,3.")] = "1,2,3",
    products: Annotated[str, typer.Option("--products", help="Products per case.")] = "1,2,3",
    planners: Annotated[
        str,
        typer.Option(
            "--planners",
            help="Planners; the first runs the whole loop, the others plan on the same "
            "detections and words. Unavailable ones are skipped with a note.",
        ),
    ] = "rules,local",
    execute: Annotated[
        bool, typer.Option("--execute/--no-execute", help="Pick and insert in the twin.")
    ] = True,
    seed: Annotated[int, typer.Option("--seed", help="Base seed of layouts and words.")] = 0,
    out: Annotated[
        Path, typer.Option("--out", help="Results: bench.json, trials.csv, bench.png")
    ] = Path("out/bench"),
    runs: Annotated[Path, typer.Option("--runs", help="Folder that keeps every run.")] = Path(
        "runs"
    ),
    config: Annotated[Path | None, typer.Option("--config", help="Cell TOML.")] = None,
) -> None:
    """Cases × products × trials in the twin for every planner: the paper's Table 2 and more.

    Each trial stages a new random layout and generates new operator words. Prints Table 2
    (correct plans / trials per case and planner), detection recall, localization error,
    end-to-end assembly success (from the physics) and latency per stage; writes JSON, CSV, PNG.
    """
    from rich.progress import Progress

    from covillm.planning.planner import PlanningError, make_planner
    from covillm.studies.table2 import run_trial, summary, table2, write_results

    console = Console()
    cfg = load_config(config)
    names = [p.strip() for p in planners.split(",") if p.strip()]
    if not names:
        raise InputError("--planners is empty")
    built = []
    for name in names:
        try:
            built.append(make_planner(name, cfg.planner))
        except PlanningError as exc:
            if not built:
                raise
            console.print(f"[yellow]skipping planner {name}: {exc}[/]")
    chosen = _products(cases, products)
    results = []
    with Progress(console=console) as progress:
        task = progress.add_task("trials", total=len(chosen) * trials)
        for prod in chosen:
            for t in range(1, trials + 1):
                results.append(
                    run_trial(prod, t, built[0], built[1:], cfg, runs, execute, seed)  # type: ignore[arg-type]
                )
                progress.advance(task)
    t2 = table2(results)
    table = Table(title=f"Correct plans / trials ({trials} per product)")
    table.add_column("Case")
    for p in t2:
        table.add_column(p)
    for c in sorted({r.case for r in results}):
        table.add_row(f"Case {c}", *[f"{t2[p][c][0]}/{t2[p][c][1]}" for p in t2])
    console.print(table)
    s = summary(results)
    assembled = (f"assembly success {100 * float(s['assembly_success']):.1f}%"  # type: ignore[arg-type]
                 if execute else "assembly not run (--no-execute)")
    console.print(
        f"detection recall {100 * float(s['detection_recall']):.1f}% · "  # type: ignore[arg-type]
        f"false detections {s['false_detections']} · "
        f"max localization error {s['loc_error_mm_max']:.2f} mm · {assembled}"
    )
    paths = write_results(results, out)
    console.print(f"results: {', '.join(str(p) for p in paths.values())}")
