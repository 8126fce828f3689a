"""What the grounder understood from the operator's words, in plain data.

``Cues`` is the part of the words a planner's reply is checked against (the validator reads it):

- ``assignments``: component → detection id, only where a cue resolved to exactly one detection;
- ``instructed``: the components the instruction asks for, in the instructed order;
- ``ordered``: whether the words fix that order (``"assemble everything"`` does not);
- ``all_parts``: the instruction asks for every detected part;
- ``issues``: what makes the request impossible to execute as said. ``blocking`` issues (unknown
  part, contradiction, ambiguity, a cue pointing at nothing, no instruction, an instructed part
  never located) forbid any plan; the others only mean the parser did not understand some words.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from covillm.errors import InputError


class GroundingError(InputError):
    """The grounder was given unusable input (no messages, no detections)."""


@dataclass(frozen=True)
class Issue:
    """One reason to ask back: a machine-readable ``code`` and the question for the operator."""

    code: str
    message: str
    blocking: bool = True


@dataclass(frozen=True)
class Cues:
    assignments: dict[str, int] = field(default_factory=dict)
    instructed: tuple[str, ...] = ()
    ordered: bool = False
    all_parts: bool = False
    issues: tuple[Issue, ...] = ()

    @property
    def blocking(self) -> tuple[Issue, ...]:
        return tuple(i for i in self.issues if i.blocking)


@dataclass(frozen=True)
class Grounding:
    """The grounder's answer: a full assignment in assembly order, or a question.

    ``steps`` lists ``(component, detection_id)`` in assembly order when ``question`` is None.
    """

    cues: Cues
    steps: tuple[tuple[str, int], ...] = ()
    question: str | None = None
    code: str | None = None

    @property
    def ok(self) -> bool:
        return self.question is None
