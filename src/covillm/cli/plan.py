"""``covillm plan``: detections + the operator's words → an ordered, validated plan or a question.

Exit codes: 0 a plan, 3 a question for the operator, 2 unreadable or invalid input (one line on
stderr). ``--interactive`` asks the question at the terminal, merges the answer with what was said
and plans again.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from covillm.catalog import load_catalog
from covillm.cli.app import app
from covillm.config import PlannerSettings, load_config
from covillm.errors import InputError
from covillm.perception.detections import read_detections
from covillm.planning.plan import Plan
from covillm.planning.planner import PlanOutcome, make_planner

EXIT_CLARIFY = 3


def _show(outcome: PlanOutcome, as_json: bool) -> None:
    if as_json:
        typer.echo(json.dumps(outcome.to_json()))
        return
    console = Console()
    if isinstance(outcome.result, Plan):
        table = Table(title=f"plan ({outcome.planner}, {1000 * outcome.latency_s:.1f} ms)")
        for col in ("step", "component", "detection", "target slot", "pick (base, m)"):
            table.add_column(col)
        for s in outcome.result.steps:
            pick = (
                "—"
                if s.pick_base_m is None
                else "(" + ", ".join(f"{x:.3f}" for x in s.pick_base_m) + ")"
            )
            table.add_row(str(s.step), s.component, str(s.detection_id), s.target, pick)
        console.print(table)
    else:
        console.print(f"[bold yellow]question:[/] {outcome.result.question}")


@app.command("plan")
def plan_command(
    detections: Annotated[
        Path | None, typer.Option("--detections", "-d", help="detections.json")
    ] = None,
    say: Annotated[
        list[str] | None, typer.Option("--say", "-s", help="operator message (repeatable)")
    ] = None,
    planner: Annotated[
        str | None,
        typer.Option(help="rules | openai | local | local-ft | local-ft-gguf | auto "
                     "(default: config, rules)"),
    ] = None,
    config: Annotated[Path | None, typer.Option(help="cell TOML (planner section)")] = None,
    model: Annotated[
        str | None,
        typer.Option(help="OpenAI model id for --planner openai, e.g. a fine-tuned ft:... id"),
    ] = None,
    base_url: Annotated[
        str | None, typer.Option(help="OpenAI-compatible server, e.g. http://127.0.0.1:8080/v1")
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON only")] = False,
    interactive: Annotated[
        bool, typer.Option(help="ask the question here and merge the answer")
    ] = False,
) -> None:
    """Plan the assembly from the operator's words (offline by default: the rules planner)."""
    if detections is None:
        raise InputError("covillm plan needs --detections FILE (from covillm localize)")
    if not say:
        raise InputError("covillm plan needs the operator's words: --say TEXT (repeatable)")
    settings = load_config(config).planner if config else PlannerSettings()
    if model is not None:
        settings = settings.model_copy(update={"openai_model": model})
    if base_url is not None:
        settings = settings.model_copy(update={"base_url": base_url})
    scene = read_detections(detections)
    chosen = make_planner(planner or settings.planner, settings, load_catalog())
    messages = list(say)
    outcome = chosen.plan(scene, messages)
    while interactive and not outcome.ok:
        question = getattr(outcome.result, "question", "")
        try:
            answer = typer.prompt(question, err=True)
        except (EOFError, typer.Abort):
            break
        if not answer.strip():
            break
        messages.append(answer)
        outcome = chosen.plan(scene, messages)
    _show(outcome, as_json)
    if not outcome.ok:
        sys.exit(EXIT_CLARIFY)
