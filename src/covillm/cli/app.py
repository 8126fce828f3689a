"""The typer application that every ``covillm`` command registers on."""

from __future__ import annotations

import typer

from covillm import __version__

app = typer.Typer(
    name="covillm",
    help=(
        "CoViLLM: a robot assembles parts it has never seen, guided by an operator's words.\n\n"
        "Pipeline: localize parts in depth (Algorithm 1) → base-frame positions (Eye2Hand) → "
        "operator names parts by where they lie → planner builds an ordered, validated plan → "
        "the arm (or its MuJoCo twin) picks and places."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        print(f"covillm {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Commands: demo, console, run, runs, check, calibrate, bench, replay, localize, plan, twin,
    study, dataset, finetune."""
