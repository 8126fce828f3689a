"""Where the loop meets the memory of components (one place, three calls).

- :func:`annotate` after localization: each detection's signature, and the memory's suggestions
  written into the detections (table, overlay, the planner's facts);
- :func:`planner_messages` before planning: the operator's confirmation ("yes", "as suggested")
  turned into naming words (:func:`covillm.memory.confirm.confirmation_messages`);
- :func:`remember` after a successful run: the signature of every part the plan named.
"""

from __future__ import annotations

from covillm.memory.confirm import confirmation_messages
from covillm.memory.signature import Signature, signatures
from covillm.memory.store import ComponentMemory
from covillm.perception.detections import DetectionsFile, Suggestion
from covillm.perception.localize import Localization
from covillm.planning.plan import Plan


def annotate(
    memory: ComponentMemory, loc: Localization, top_band_m: float
) -> tuple[DetectionsFile, dict[int, Signature]]:
    """The detections file with the memory's suggestions, and every detection's signature."""
    sigs = signatures(loc, top_band_m)
    return with_suggestions(loc.to_file(), memory.suggest(sigs)), sigs


def with_suggestions(
    data: DetectionsFile, suggestions: dict[int, tuple[str, float]]
) -> DetectionsFile:
    dets = [
        d.model_copy(update={"suggestion": Suggestion(name=s[0], confidence=round(s[1], 4))})
        if (s := suggestions.get(d.id)) is not None
        else d
        for d in data.detections
    ]
    return data.model_copy(update={"detections": dets})


def planner_messages(
    first: str, detections: DetectionsFile, trust_memory: bool
) -> tuple[list[str], bool]:
    """The planner's first messages for the operator's first words; whether the memory's
    suggestions were taken (see :mod:`covillm.memory.confirm`)."""
    return confirmation_messages(first, detections, trust_memory)


def remember(
    memory: ComponentMemory, plan: Plan, sigs: dict[int, Signature], run_id: str | None
) -> int:
    """Store the signature of each part the plan named; how many were stored."""
    n = 0
    for step in plan.steps:
        sig = sigs.get(step.detection_id)
        if sig is not None:
            memory.remember(step.component, sig, run_id)
            n += 1
    return n
