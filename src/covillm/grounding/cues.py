"""What the grounder understood from the operator's words, in plain data.

``Cues`` is the part of the words a planner's reply is checked against (the validator reads it):

- ``assignments``: component → detection id, only where a cue resolved to exactly one detection;
- ``instructed``: the components the instruction asks for, in the instructed order;
- ``ordered``: whether the words fix that order (``"assemble everything"`` does not);
- ``all_parts``: the instruction asks for every detected part (but those in ``left_out``:
  "everything except the two in the middle");
- ``issues``: what makes the request impossible to execute as said. ``blocking`` issues (unknown
  part, contradiction, ambiguity, a cue pointing at nothing, no instruction, an instructed part
  never located) forbid any plan; the others only mean the parser did not understand some words.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from covillm.errors import InputError


class GroundingError(InputError):
    """The grounder was given unusable input (no messages, no detections)."""


class IssueCode(StrEnum):
    """Why the grounder asks back (a ``StrEnum``: each member equals its value as a string).

    Listed in the order questions are asked: the first blocking issue leads the question.
    """

    UNKNOWN_PART = "unknown_part"
    CONTRADICTION = "contradiction"
    AMBIGUOUS_REFERENCE = "ambiguous_reference"
    INCOMPLETE_NAME = "incomplete_name"
    NO_MATCH = "no_match"
    AMBIGUOUS_LOCATION = "ambiguous_location"
    UNRESOLVED_REFERENCE = "unresolved_reference"
    UNNAMED_LOCATION = "unnamed_location"
    UNNAMED_INSTRUCTED = "unnamed_instructed"
    UNNAMED_PART = "unnamed_part"
    AMBIGUOUS_ORDER = "ambiguous_order"
    TOO_MANY = "too_many"
    NO_INSTRUCTION = "no_instruction"
    LISTING_COUNT = "listing_count"
    REPEATED_IN_ORDER = "repeated_in_order"
    UNPARSED = "unparsed"

    @property
    def priority(self) -> int:
        """Rank among the questions (lower is asked first); the last four rank 50 alike."""
        rank = list(IssueCode).index(self)
        return rank if rank <= list(IssueCode).index(IssueCode.NO_INSTRUCTION) else 50


@dataclass(frozen=True)
class Issue:
    """One reason to ask back: a machine-readable ``code`` and the question for the operator."""

    code: IssueCode
    message: str
    blocking: bool = True


@dataclass(frozen=True)
class Cues:
    assignments: dict[str, int] = field(default_factory=dict)
    instructed: tuple[str, ...] = ()
    ordered: bool = False
    all_parts: bool = False
    issues: tuple[Issue, ...] = ()
    left_out: tuple[int, ...] = ()

    @property
    def blocking(self) -> tuple[Issue, ...]:
        return tuple(i for i in self.issues if i.blocking)

    @property
    def unsure(self) -> tuple[Issue, ...]:
        """Words the grounder did not understand (non-blocking issues): its ``instructed`` may
        then be incomplete, so a planner that read more is held only to the confident cues."""
        return tuple(i for i in self.issues if not i.blocking)


@dataclass(frozen=True)
class Grounding:
    """The grounder's answer: a full assignment in assembly order, or a question.

    ``steps`` lists ``(component, detection_id)`` in assembly order when ``question`` is None.
    """

    cues: Cues
    steps: tuple[tuple[str, int], ...] = ()
    question: str | None = None
    code: IssueCode | None = None

    @property
    def ok(self) -> bool:
        return self.question is None
