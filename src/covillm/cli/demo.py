"""``covillm demo`` (the loop in the twin) and ``covillm run`` (the loop on the real cell).

Both build a :class:`~covillm.cell.loop.Cell` from a backend and hand it to the same
:class:`~covillm.cell.loop.AssemblyLoop`; only these commands choose the backend.
"""

from __future__ import annotations

import json
import random
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from covillm.cli.app import app
from covillm.config import CellConfig, load_config
from covillm.errors import InputError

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
    video: Annotated[
        Path | None,
        typer.Option("--video", help="Record the twin's assembly: demo.mp4, or a small .gif."),
    ] = None,
    mount_seed: Annotated[
        int | None, typer.Option("--mount-seed", help="Mount the twin's camera off its design "
                                 "pose by this seed's offset (as `calibrate hand-eye --twin`).")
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

    if video is not None and video.suffix.lower() not in (".mp4", ".gif"):
        raise InputError(f"--video must end in .mp4 or .gif, got {video.name}")
    console = Console()
    cfg = load_config(config)
    prod = get_product(case, product)
    parts = list(prod.parts)
    memory = ComponentMemory.beside(runs)
    words: list[int] = []
    for k in range(repeat):
        options = _RunOptions(planner, interactive, runs, video if k == 0 else None, mount_seed)
        code, n_words = _one_run(console, cfg, prod.label, parts, seed + k, options, memory,
                                 confirm=k > 0)
        words.append(n_words)
        if code:
            raise typer.Exit(code)
    if repeat > 1:
        saved = [words[0] - n for n in words[1:]]
        console.print(
            "operator words per run: " + ", ".join(str(n) for n in words)
            + "; words saved on each repeat against the first run: "
            + ", ".join(f"{n} ({100 * n / max(words[0], 1):.0f} %)" for n in saved)
        )


@dataclass(frozen=True)
class _RunOptions:
    planner: str
    interactive: bool
    runs: Path
    video: Path | None
    mount_seed: int | None


def _one_run(
    console: Console,
    cfg: CellConfig,
    label: str,
    parts: list[str],
    seed: int,
    opt: _RunOptions,
    memory: ComponentMemory,
    confirm: bool,
) -> tuple[int, int]:
    """One loop in the twin; (exit code, the operator's words in it)."""
    from covillm.cell.loop import AssemblyLoop
    from covillm.cell.operator import Operator, TerminalOperator
    from covillm.cell.records import RunRecord
    from covillm.cell.simulated_operator import ConfirmingOperator, SimulatedOperator
    from covillm.cell.twin_adapter import twin_loop_cell
    from covillm.cli.run import exit_on_fault
    from covillm.planning.planner import make_planner
    from covillm.twin.cell import TwinCell

    console.rule(f"CoViLLM demo · {label}: {', '.join(parts)} · seed {seed}")
    t0 = time.perf_counter()
    with console.status("building the twin cell"):
        if opt.mount_seed is None:
            twin = TwinCell(cfg, parts, seed)
        else:
            from covillm.studies.calibration_twin import twin_cell

            twin = twin_cell(opt.mount_seed, cfg, target=False, parts=tuple(parts),
                             scene_seed=seed)
    console.print(f"[green]✓[/] twin      [dim]{(time.perf_counter() - t0) * 1000:8.1f} ms[/]")
    plan_engine = make_planner(opt.planner, cfg.planner)
    record = RunRecord.create(
        opt.runs, kind="demo", product=label, planner=opt.planner, seed=seed, parts=parts
    )
    operator: Operator
    if opt.interactive:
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
        if cfg.board.xyz is not None:  # a measured board: the slots follow from it
            from covillm.calibration.board_pose import slot_pose

            cell.slot_pose = lambda s: slot_pose(s, cfg)
        loop = AssemblyLoop(cell, plan_engine, operator, cfg, record, console, memory=memory)
        if opt.video is None:
            result = loop.run()
        else:
            from covillm.twin.video import TwinVideo

            with TwinVideo(twin.robot, opt.video) as rec:
                result = loop.run()
            speed = f"{rec.frames} frames at {rec.fps} fps, {rec.speed:g}x the simulated time"
            console.print(f"video: {opt.video} ({speed})")
        said = [m for m in record.path("words.jsonl").read_text().splitlines() if m]
        n_words = sum(
            len(json.loads(m)["text"].split()) for m in said if json.loads(m)["role"] == "operator"
        )
        console.print(f"run kept in {record.folder} · the operator said {n_words} words")
        exit_on_fault(result)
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
