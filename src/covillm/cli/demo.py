"""``covillm demo`` (the loop in the twin) and ``covillm run`` (the loop on the real cell).

Both build a :class:`~covillm.cell.loop.Cell` from a backend and hand it to the same
:class:`~covillm.cell.loop.AssemblyLoop`; only these commands choose the backend.
"""

from __future__ import annotations

import json
import random
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from covillm.cli.app import app
from covillm.config import CellConfig, load_config

if TYPE_CHECKING:
    from covillm.memory.store import ComponentMemory
    from covillm.twin.cell import TwinCell

EXIT_FAILED = 1

_DEMO_HELP = """Run the whole collaborative loop in the MuJoCo twin (no hardware, key or server).

Stages: scan pose → capture a burst (simulated D435 through the real librealsense filters) →
localize (Algorithm 1) → base frame → operator words (generated from the scene in natural
phrasing, or typed with --interactive) → plan, asking back until clear → approve → pick and
insert each part → check each step from the twin's physics.

Exit code 0 only when the physics confirms every instructed part in its slot, in order;
1 when a step failed; 2 on bad input; 3 when the plan stayed unclear.
The run is kept under --runs (depth, detections, overlay, words, plan, robot commands, timings).
"""


def _final_table(console: Console, twin: TwinCell, parts: list[str]) -> bool:
    from covillm.twin.success import part_in_slot, slot_error

    table = Table(title="Assembled board, checked from the physics")
    for col in ("part", "in slot", "lateral (mm)", "depth (mm)", "tilt (°)"):
        table.add_column(col)
    all_ok = True
    for name in parts:
        ok = part_in_slot(twin.scene, name)
        e = slot_error(twin.scene, name)
        all_ok &= ok
        table.add_row(
            name,
            "[green]yes[/]" if ok else "[red]no[/]",
            f"{e.lateral * 1000:.2f}",
            f"{e.depth * 1000:.2f}",
            f"{np.degrees(e.tilt):.1f}",
        )
    console.print(table)
    return all_ok


@app.command("demo", help=_DEMO_HELP)
def demo(
    case: Annotated[
        int, typer.Option("--case", help="Table 1 case: 1 (2 parts) … 3 (4 parts).")
    ] = 3,
    product: Annotated[int, typer.Option("--product", help="Product of the case (1-3).")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Layout, noise and phrasing seed.")] = 0,
    planner: Annotated[
        str, typer.Option("--planner", help="rules | local | openai | auto (default: rules).")
    ] = "rules",
    interactive: Annotated[
        bool, typer.Option("--interactive", help="Type the operator's words yourself.")
    ] = False,
    runs: Annotated[Path, typer.Option("--runs", help="Folder that keeps every run.")] = Path(
        "runs"
    ),
    config: Annotated[
        Path | None, typer.Option("--config", help="Cell TOML (defaults: the paper's setup).")
    ] = None,
    repeat: Annotated[
        int,
        typer.Option(
            "--repeat",
            min=1,
            max=20,
            help="Assemble the product this many times, each on a fresh layout (seed, seed+1, "
            "…). Parts named in a successful run are remembered (RUNS/memory.sqlite); on later "
            "runs the memory suggests names and the simulated operator only confirms them.",
        ),
    ] = 1,
) -> None:
    from covillm.memory.store import ComponentMemory
    from covillm.products import get_product

    console = Console()
    cfg = load_config(config)
    prod = get_product(case, product)
    parts = list(prod.parts)
    memory = ComponentMemory.beside(runs)
    words: list[int] = []
    for k in range(repeat):
        code, n_words = _one_run(
            console, cfg, prod.label, parts, seed + k, planner, interactive, runs, memory,
            confirm=k > 0,
        )
        words.append(n_words)
        if code:
            raise typer.Exit(code)
    if repeat > 1:
        console.print(
            "operator words per run: " + ", ".join(str(n) for n in words)
            + f" (saved on the repeats: {words[0] - min(words[1:])} words or more)"
        )


def _one_run(
    console: Console,
    cfg: CellConfig,
    label: str,
    parts: list[str],
    seed: int,
    planner: str,
    interactive: bool,
    runs: Path,
    memory: ComponentMemory,
    confirm: bool,
) -> tuple[int, int]:
    """One loop in the twin; (exit code, the operator's words in it)."""
    from covillm.cell.loop import AssemblyLoop
    from covillm.cell.operator import Operator, TerminalOperator
    from covillm.cell.records import RunRecord
    from covillm.cell.simulated_operator import ConfirmingOperator, SimulatedOperator
    from covillm.cell.twin_adapter import twin_loop_cell
    from covillm.planning.planner import make_planner
    from covillm.twin.cell import TwinCell

    console.rule(f"CoViLLM demo · {label}: {', '.join(parts)} · seed {seed}")
    t0 = time.perf_counter()
    with console.status("building the twin cell"):
        twin = TwinCell(cfg, parts, seed)
    console.print(f"[green]✓[/] twin      [dim]{(time.perf_counter() - t0) * 1000:8.1f} ms[/]")
    plan_engine = make_planner(planner, cfg.planner)
    record = RunRecord.create(
        runs, kind="demo", product=label, planner=planner, seed=seed, parts=parts
    )
    operator: Operator
    if interactive:
        operator = TerminalOperator(console)
    else:
        kind = ConfirmingOperator if confirm else SimulatedOperator
        operator = kind(
            lambda: [(t.name, t.top_center) for t in twin.ground_truth()],
            parts,
            random.Random(seed),
        )
    with twin:
        twin.robot.connect()
        cell = twin_loop_cell(twin)
        loop = AssemblyLoop(cell, plan_engine, operator, cfg, record, console, memory=memory)
        result = loop.run()
        said = [m for m in record.path("words.jsonl").read_text().splitlines() if m]
        n_words = sum(
            len(json.loads(m)["text"].split())
            for m in said
            if json.loads(m)["role"] == "operator"
        )
        console.print(f"run kept in {record.folder} · the operator said {n_words} words")
        if result.status in ("clarify", "rejected"):
            console.print(f"[yellow]{result.message}[/]")
            return 3, n_words
        assembled = _final_table(console, twin, parts) if result.plan else False
    ok = result.status == "success" and assembled and result.steps_done == len(parts)
    if ok:
        console.print(f"[bold green]assembled {label} in order: {', '.join(parts)}[/]")
        return 0, n_words
    console.print(f"[bold red]not assembled:[/] {result.message}")
    return EXIT_FAILED, n_words


__all__ = ["demo"]
