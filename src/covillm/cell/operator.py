"""The operator's side of the loop: words in, questions answered, plans approved.

:class:`ScriptedOperator` replays prepared messages (demo, bench, tests);
:class:`TerminalOperator` asks a person at the terminal.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

from rich.console import Console
from rich.prompt import Confirm, Prompt

from covillm.perception.detections import DetectionsFile, detections_table
from covillm.planning.plan import Plan


class Operator(ABC):
    @abstractmethod
    def words(self, detections: DetectionsFile) -> str:
        """The first message, given what the overlay shows: which part is which, and what to
        assemble in which order."""

    @abstractmethod
    def answer(self, question: str) -> str | None:
        """An answer to a question asked back, or ``None`` to give up."""

    @abstractmethod
    def approve(self, plan: Plan) -> bool:
        """Whether the shown plan may be executed."""


class ScriptedOperator(Operator):
    def __init__(self, message: str, answers: Sequence[str] = (), approve: bool = True) -> None:
        self.message = message
        self.answers = list(answers)
        self._approve = approve
        self.questions: list[str] = []

    def words(self, detections: DetectionsFile) -> str:
        return self.message

    def answer(self, question: str) -> str | None:
        self.questions.append(question)
        return self.answers.pop(0) if self.answers else None

    def approve(self, plan: Plan) -> bool:
        return self._approve


class TerminalOperator(Operator):
    def __init__(self, console: Console, message: str | None = None) -> None:
        self.console = console
        self.message = message

    def words(self, detections: DetectionsFile) -> str:
        table = detections_table(detections, "Localized parts (ids as on the overlay)")
        self.console.print(table)
        if self.message:
            self.console.print(f"[bold]operator:[/] {self.message}")
            return self.message
        return Prompt.ask(
            "[bold]Which part is which, and what should be assembled in which order?[/]",
            console=self.console,
        )

    def answer(self, question: str) -> str | None:
        reply = Prompt.ask(
            f"[yellow]{question}[/] (empty to stop)", console=self.console, default=""
        )
        return reply or None

    def approve(self, plan: Plan) -> bool:
        return Confirm.ask("Execute this plan on the robot?", console=self.console, default=False)
