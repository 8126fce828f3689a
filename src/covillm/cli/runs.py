"""``covillm runs``: the kept runs and how each ended (runs of dead processes marked first)."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from covillm.cli.app import app

_STYLE = {"success": "green", "running": "cyan", "interrupted": "magenta", "failed": "red"}


@app.command("runs")
def runs_cmd(
    runs: Annotated[Path, typer.Option("--runs", help="Folder that keeps every run.")] = Path(
        "runs"
    ),
    limit: Annotated[int, typer.Option("--limit", min=1, help="How many, newest first.")] = 20,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON lines.")] = False,
) -> None:
    """List the runs under --runs with their status and steps done.

    First marks every run left "running" by a process that is gone (killed, crashed, power lost:
    nobody holds its run.lock) as "interrupted", with the steps its steps.jsonl shows finished.
    """
    from covillm.cell.records import list_runs, recover

    if runs.exists() and not runs.is_dir():
        from covillm.errors import InputError

        raise InputError(f"--runs {runs} is not a folder")
    recovered = {r["run_id"] for r in recover(runs)}
    rows = list_runs(runs, limit)
    if as_json:
        for row in rows:
            print(json.dumps(row))
        return
    console = Console()
    if not rows:
        console.print(f"no runs under {runs}")
        return
    table = Table(title=f"Runs under {runs} (newest first)")
    for col in ("run", "kind", "started", "status", "steps", "message"):
        table.add_column(col)
    for row in rows:
        status = str(row["status"])
        style = _STYLE.get(status, "yellow")
        mark = " (now)" if row["run_id"] in recovered else ""
        table.add_row(
            str(row["run_id"]),
            str(row["kind"]),
            time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(row["started"]))),
            f"[{style}]{status}{mark}[/]",
            f"{row['steps_done']}/{row['steps_total']}",
            str(row["message"] or "")[:80],
        )
    console.print(table)
