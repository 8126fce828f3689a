"""The operator's confirmation of the memory's suggestions, as words the planner understands.

The loop shows "#3 looks like the small gear (0.97)". The operator answers in one message:

- a confirmation (:data:`CONFIRM_PHRASES`: "yes", "as suggested", "that's right", ...) plus,
  usually, what to assemble in which order ("yes, small gear first, then the small square pin");
- or naming words of their own ("#3 is the big gear"), which override a suggestion for that part.

:func:`confirmation_messages` turns this into the message list a planner takes: first one clause
per suggestion (``"#3 is the small gear."``), then the operator's words without the confirmation
phrase; the planner merges messages so that a later one overrides an earlier one about the same
part or detection, so an operator's own naming wins over a suggestion. Without a confirmation
the suggestions are left out (nothing is classified from memory), unless ``trust`` is set
(``planner.trust_memory``).
"""

from __future__ import annotations

import re

from covillm.perception.detections import DetectionsFile

CONFIRM_PHRASES = (
    "as suggested", "as you suggested", "like you suggested", "as proposed", "as shown",
    "that's right", "that is right", "thats right", "all correct", "all right", "correct",
    "confirmed", "confirm", "agreed", "yes", "yeah", "yep", "ok", "okay",
)
"""Phrases that accept the memory's suggestions (matched as whole words, case-insensitive)."""

_PATTERN = re.compile(
    r"\b(?:" + "|".join(re.escape(p) for p in CONFIRM_PHRASES) + r")\b[\s,.;:!-]*",
    re.IGNORECASE,
)


def is_confirmation(message: str) -> bool:
    """Whether ``message`` accepts the suggestions (holds a confirmation phrase)."""
    return _PATTERN.search(message) is not None


def suggestion_clauses(detections: DetectionsFile) -> str:
    """``"#3 is the small gear. #5 is the big circular pin."`` for every suggestion."""
    return " ".join(
        f"#{d.id} is the {d.suggestion.name}."
        for d in detections.detections
        if d.suggestion is not None
    )


def confirmation_messages(
    message: str, detections: DetectionsFile, trust: bool = False
) -> tuple[list[str], bool]:
    """The planner's messages for the operator's ``message`` and whether the suggestions were
    taken (confirmed, or trusted); ``[message]`` unchanged when there is nothing to take."""
    clauses = suggestion_clauses(detections)
    confirmed = is_confirmation(message)
    if not clauses or not (confirmed or trust):
        return [message], False
    rest = _PATTERN.sub(" ", message).strip(" ,.;:!-") if confirmed else message
    return ([clauses, rest] if rest.strip() else [clauses]), True
