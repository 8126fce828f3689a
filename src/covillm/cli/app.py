"""The typer application that every ``covillm`` command registers on."""

from __future__ import annotations

import typer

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
