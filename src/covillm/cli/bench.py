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
    workers: Annotated[
        int, typer.Option("--workers", min=1, help="Trials in parallel processes (1: serial).")
    ] = 1,
    ray: Annotated[
        str | None,
        typer.Option(
            "--ray",
            help="Run trials as Ray tasks: 'local' (a Ray on this machine, --workers CPUs) or "
            "a cluster address (auto, ray://head:10001). Needs the 'ray' extra.",
        ),
    ] = None,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="Discard OUT/trials.jsonl instead of resuming it.")
    ] = False,
) -> None:
    """Cases × products × trials in the twin for every planner: the paper's Table 2 and more.

    Each trial stages a new random layout and generates new operator words. Prints Table 2
    (correct plans / trials per case and planner), detection recall, localization error,
    end-to-end assembly success (from the physics) and latency per stage; writes JSON, CSV, PNG.
    Every finished trial is appended to OUT/trials.jsonl at once; running the same sweep again
    skips the trials already there (an interrupted sweep resumes). A trial's result does not
    depend on --workers or --ray.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    from covillm.planning.planner import PlanningError, make_planner
    from covillm.studies.sweep import ResultStream, run_sweep, specs, use_planners
    from covillm.studies.table2 import summary, table2, write_results

    console = Console()
    cfg = load_config(config)
    names = [p.strip() for p in planners.split(",") if p.strip()]
    if not names:
        raise InputError("--planners is empty")
    built, kept = [], []
    for name in names:
        try:
            built.append(make_planner(name, cfg.planner))
            kept.append(name)
        except PlanningError as exc:
            if not built:
                raise
            console.print(f"[yellow]skipping planner {name}: {exc}[/]")
    use_planners(kept, built)
    chosen = _products(cases, products)
    todo = specs([(p.case, p.product) for p in chosen], trials, seed,  # type: ignore[attr-defined]
                 kept, execute, runs, cfg)
    settings = {"planners": kept, "execute": execute, "config": cfg.model_dump(mode="json")}
    stream = ResultStream(out / "trials.jsonl", settings, fresh)
    resumed = sum(1 for s in todo if s.key in stream.done)
    if resumed:
        console.print(f"resuming: {resumed} of {len(todo)} trials already in {stream.path}")
    columns = (*Progress.get_default_columns()[:1], BarColumn(), MofNCompleteColumn(),
               TimeElapsedColumn())
    try:
        with Progress(*columns, console=console) as progress:
            task = progress.add_task("trials", total=len(todo), completed=resumed)
            results = run_sweep(todo, stream, workers, ray,
                                on_trial=lambda spec, r: progress.advance(task))
    except KeyboardInterrupt:
        console.print(f"interrupted: {len(stream.done)} of {len(todo)} trials kept in "
                      f"{stream.path}; run the same command again to resume")
        raise typer.Exit(130) from None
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
