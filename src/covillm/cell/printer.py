"""The loop's events printed at the terminal (a :class:`~covillm.cell.events.LoopListener`)."""

from __future__ import annotations

from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from covillm.cell.events import Event, Finished, Localized, PlanReady, Said, StageDone, StepDone
from covillm.planning.plan import Plan


class ConsolePrinter:
    """One line per stage (``✓ name  ms`` or ``✗ name  ms  error``), the parts found, the
    operator's words, the questions asked back, the plan as a table, each finished step.
    ``folder``: where the run is kept (named with the overlay)."""

    def __init__(self, console: Console | None = None, folder: Path | None = None) -> None:
        self.console = console or Console(stderr=True)
        self.folder = folder

    def on_event(self, event: Event) -> None:
        c = self.console
        if isinstance(event, StageDone):
            ms = event.duration_s * 1000
            if event.outcome == "ok":
                c.print(f"[green]✓[/] {event.stage:<10} [dim]{ms:8.1f} ms[/]")
            else:
                c.print(f"[red]✗[/] {event.stage:<10} [dim]{ms:8.1f} ms[/] {event.outcome}")
        elif isinstance(event, Localized):
            where = f"; overlay: {self.folder / 'overlay.png'}" if self.folder else ""
            c.print(f"  {event.count} parts localized{where}")
        elif isinstance(event, Said) and event.role == "planner":
            c.print(f"[yellow]?[/] {event.text}")
        elif isinstance(event, Said):  # the operator's words, typed or played by the demo
            c.print(f"[bold cyan]operator:[/] {escape(event.text)}")
        elif isinstance(event, PlanReady):
            c.print(plan_table(event.plan))
            if event.plan.review:  # the validator's account of words the rules did not read
                c.print("[bold]The rules did not understand every word; the planner read them "
                        "as:[/bold]")
                for line in event.plan.review:
                    c.print(f"  {line}")
        elif isinstance(event, StepDone):
            mark = "checked" if event.verified else "not checked"
            if event.verified is False:
                mark = "[red]check failed[/]"
            c.print(f"  step {event.step}: {event.component} → {event.target} ({mark})")
        elif isinstance(event, Finished) and event.error is not None:
            c.print(f"[red]run failed in {event.failed_in}: {event.error}[/]")


def plan_table(plan: Plan) -> Table:
    table = Table(title="Assembly plan", show_lines=False)
    for col in ("step", "part", "detection", "pick (base, mm)", "target slot"):
        table.add_column(col)
    for s in plan.steps:
        pick = "—" if s.pick_base_m is None else ", ".join(f"{v * 1000:.1f}" for v in s.pick_base_m)
        table.add_row(str(s.step), s.component, f"#{s.detection_id}", pick, s.target)
    return table
