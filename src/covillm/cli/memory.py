"""``covillm memory list|forget|export``: the memory of components beside the runs index."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from covillm.cli.app import app
from covillm.errors import InputError

memory_app = typer.Typer(
    help="The memory of components: signatures of parts the operator named in successful runs "
    "(runs/memory.sqlite), used to suggest names on later scans.",
    no_args_is_help=True,
)
app.add_typer(memory_app, name="memory")

_RUNS = typer.Option("--runs", help="Folder of the runs index; the memory is RUNS/memory.sqlite.")


def _open(runs: Path):
    from covillm.memory.store import ComponentMemory

    return ComponentMemory.beside(runs)


@memory_app.command("list", help="Every remembered part: name, run, and its signature in mm.")
def list_(runs: Annotated[Path, _RUNS] = Path("runs")) -> None:
    entries = _open(runs).entries()
    table = Table(title=f"{len(entries)} remembered signatures · {runs / 'memory.sqlite'}")
    for col in ("id", "name", "when", "run", "top L×W (mm)", "area (mm²)", "height (mm)",
                "circularity", "px across"):
        table.add_column(col)
    for e in entries:
        s = e.signature
        table.add_row(
            str(e.id), e.name, time.strftime("%Y-%m-%d %H:%M", time.localtime(e.created)),
            e.run_id or "—", f"{s.length_m * 1000:.1f}×{s.width_m * 1000:.1f}",
            f"{s.area_m2 * 1e6:.0f}", f"{s.height_m * 1000:.1f}", f"{s.circularity:.2f}",
            f"{s.pixels_across:.0f}",
        )
    Console().print(table)


@memory_app.command("forget", help="Forget one part's signatures (by name), or --all of them.")
def forget(
    name: Annotated[str | None, typer.Argument(help="Catalog name, e.g. 'small gear'.")] = None,
    all_: Annotated[bool, typer.Option("--all", help="Forget every remembered part.")] = False,
    runs: Annotated[Path, _RUNS] = Path("runs"),
) -> None:
    if (name is None) == (not all_):
        raise InputError("give a part name or --all (not both)")
    memory = _open(runs)
    if name is not None and name not in memory.names():
        known = ", ".join(memory.names()) or "nothing remembered"
        raise InputError(f"no remembered part named {name!r} (remembered: {known})")
    n = memory.forget(name)
    Console().print(f"forgot {n} signature{'s' if n != 1 else ''}")


@memory_app.command("export", help="Write every remembered signature to a JSON file.")
def export(
    out: Annotated[Path, typer.Argument(help="JSON file to write.")],
    runs: Annotated[Path, _RUNS] = Path("runs"),
) -> None:
    path = _open(runs).export(out)
    Console().print(f"wrote {path}")


__all__ = ["memory_app"]
