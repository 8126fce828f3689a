"""``covillm run`` (the loop on the real cell) and ``covillm replay`` (re-plan a recorded run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console

from covillm.cli.app import app
from covillm.config import load_config

if TYPE_CHECKING:
    from covillm.cell.outcome import LoopResult

_RUN_HELP = """Run the collaborative loop on the real cell: D435 on the flange, xArm 6 at robot.ip.

It first runs the pre-flight (covillm check) and stops if any item fails.
The operator types at the terminal: first which part is which (as numbered on the overlay, which
is written to the run folder) and what to assemble in which order, then answers any question the
planner asks back. The plan is shown and NOTHING MOVES until you approve it. Ctrl-C, a robot
error, a lost camera or a planner timeout stops the arm and keeps the run recorded.
"""


def exit_on_fault(result: LoopResult) -> None:
    """An unexpected exception ended the run: one line (the arm was stopped; the traceback is
    in run.json), exit 2 via :class:`RunFailedError`."""
    from covillm.cell.errors import RunFailedError

    if result.error is not None:
        where = f"; traceback in {result.run.path('run.json')}" if result.run else ""
        raise RunFailedError(
            f"run failed in state {result.failed_in}: {result.error} (arm stopped{where})"
        )


@app.command("run", help=_RUN_HELP)
def run(
    config: Annotated[Path, typer.Option("--config", help="Cell TOML: robot.ip, extrinsic, …")],
    planner: Annotated[
        str | None, typer.Option("--planner", help="rules | local | openai | auto (config).")
    ] = None,
    say: Annotated[
        str | None, typer.Option("--say", help="The first message (otherwise asked at the prompt).")
    ] = None,
    runs: Annotated[Path, typer.Option("--runs", help="Folder that keeps every run.")] = Path(
        "runs"
    ),
) -> None:
    from covillm.calibration.board_pose import slot_pose
    from covillm.camera.realsense import RealSenseCamera
    from covillm.cell.loop import AssemblyLoop, Cell
    from covillm.cell.operator import TerminalOperator
    from covillm.cell.records import RunRecord
    from covillm.cell.recovery import recover_and_stop
    from covillm.cli.check import run_checks
    from covillm.planning.planner import make_planner
    from covillm.robot.factory import make_robot

    console = Console()
    cfg = load_config(config)
    if not run_checks(cfg):
        console.print("[red]pre-flight failed[/]: fix the FAIL lines above (covillm check)")
        raise typer.Exit(1)
    engine = make_planner(planner, cfg.planner)
    robot = make_robot(cfg)
    camera = RealSenseCamera(cfg.camera)
    for row in recover_and_stop(runs, robot):
        console.print(f"[yellow]run {row['run_id']} was interrupted: {row['message']}[/]")
    record = RunRecord.create(runs, kind="run", planner=engine.name, config=str(config))
    robot.connect()
    try:
        cell = Cell(
            camera=camera,
            robot=robot,
            slot_pose=lambda s: slot_pose(s, cfg),
            verify=None,
            name="cell",
        )
        result = AssemblyLoop(
            cell, engine, TerminalOperator(console, say), cfg, record, console
        ).run()
    finally:
        robot.disconnect()
    exit_on_fault(result)
    console.print(f"run kept in {record.folder}: {result.status} — {result.message}")
    if result.status in ("clarify", "rejected"):
        raise typer.Exit(3)
    if result.status != "success":
        raise typer.Exit(1)


@app.command("replay")
def replay_cmd(
    run_dir: Annotated[Path, typer.Argument(help="A run folder, e.g. runs/20261213-101500-ab12cd")],
    planner: Annotated[
        str | None, typer.Option("--planner", help="Planner to re-plan with (default: config).")
    ] = None,
    config: Annotated[Path | None, typer.Option("--config", help="Cell TOML.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the outcome as JSON.")] = False,
) -> None:
    """Re-plan a recorded run from its stored depth burst and operator words.

    Plays RUN/recording.db3 back through the same filters, localizes with the stored flange pose,
    plans from the stored words, and says whether the plan equals the recorded one.
    Exit 0 when a plan results, 3 when the planner asks a question.
    """
    from covillm.cell.replay import replay
    from covillm.planning.planner import make_planner

    cfg = load_config(config)
    engine = make_planner(planner, cfg.planner)
    r = replay(run_dir, engine, cfg)
    out = r.outcome.to_json()
    if as_json:
        print(json.dumps({**out, "same_as_recorded": r.same_plan}))
    else:
        console = Console()
        console.print(f"{len(r.detections.detections)} detections; words: {' | '.join(r.messages)}")
        console.print_json(json.dumps(out))
        console.print(f"same plan as recorded: {r.same_plan}")
    if out["status"] != "ok":
        raise typer.Exit(3)
