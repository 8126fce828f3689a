"""A simulated operator for the twin: sees which part is which, and says so in natural words.

A person at the cell knows the parts by sight. In the twin that knowledge is the ground truth:
each detection is matched to the staged part whose top-face centre lies nearest to its base-frame
position (within ``max_distance``), and :func:`covillm.synth.phrasing.request` then phrases
classification cues and the instruction in the image's terms, as an operator looking at the
numbered overlay would.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence

import numpy as np

from covillm.cell.operator import Operator
from covillm.errors import CovillmError
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Plan
from covillm.synth.phrasing import Request, request
from covillm.synth.scenes import Scene


class OperatorError(CovillmError):
    """The simulated operator cannot describe the scene (a part was not localized)."""


def match_truth(
    detections: DetectionsFile,
    truth: Sequence[tuple[str, Sequence[float]]],
    max_distance: float = 0.015,
) -> dict[int, str]:
    """Detection id → part name, by nearest base-frame position; unmatched detections left out."""
    out: dict[int, str] = {}
    taken: set[str] = set()
    pairs = []
    for det in detections.detections:
        if det.base_m is None:
            raise OperatorError("detections carry no base-frame positions (no flange pose)")
        for name, pos in truth:
            d = float(np.linalg.norm(np.asarray(det.base_m) - np.asarray(pos)))
            pairs.append((d, det.id, name))
    for d, det_id, name in sorted(pairs):
        if d <= max_distance and det_id not in out and name not in taken:
            out[det_id] = name
            taken.add(name)
    return out


def operator_request(
    detections: DetectionsFile,
    truth: Sequence[tuple[str, Sequence[float]]],
    order: Sequence[str],
    rng: random.Random,
    typo_rate: float = 0.25,
) -> Request:
    """Natural words naming each part of ``order`` and asking to assemble them in that order."""
    labels = match_truth(detections, truth)
    missing = [name for name in order if name not in labels.values()]
    if missing:
        raise OperatorError(f"the operator cannot point at {', '.join(missing)}: not localized")
    return request(Scene(detections, labels, tuple(order)), rng, typo_rate=typo_rate)


class SimulatedOperator(Operator):
    """Describes the parts it sees (``truth``) in generated words and approves every plan.

    A generated request may come in several messages (a person adding what they forgot): the
    first opens the conversation, each later one answers the next question asked back.

    ``truth`` is a callable so that it reads the scene when the words are needed (after the scan).
    """

    def __init__(
        self,
        truth: Callable[[], Sequence[tuple[str, Sequence[float]]]],
        order: Sequence[str],
        rng: random.Random,
        typo_rate: float = 0.25,
    ) -> None:
        self.truth = truth
        self.order = list(order)
        self.rng = rng
        self.typo_rate = typo_rate
        self.request: Request | None = None
        self.questions: list[str] = []
        self._later: list[str] = []

    def words(self, detections: DetectionsFile) -> str:
        self.request = operator_request(
            detections, self.truth(), self.order, self.rng, typo_rate=self.typo_rate
        )
        self._later = list(self.request.messages[1:])
        return self.request.messages[0]

    def answer(self, question: str) -> str | None:
        """Later messages of the request answer the questions, in order; then give up."""
        self.questions.append(question)
        return self._later.pop(0) if self._later else None

    def approve(self, plan: Plan) -> bool:
        return True


def confirming_words(
    detections: DetectionsFile,
    truth: Sequence[tuple[str, Sequence[float]]],
    order: Sequence[str],
) -> str | None:
    """What an operator who sees that every suggestion of the memory is right says: "yes, as
    suggested" and the order by name; ``None`` when a part of ``order`` has no suggestion or a
    wrong one (the operator then names the parts again)."""
    labels = match_truth(detections, truth)
    suggested = {
        d.id: d.suggestion.name for d in detections.detections if d.suggestion is not None
    }
    for det_id, name in suggested.items():
        if labels.get(det_id) != name:
            return None
    if not set(order) <= set(suggested.values()):
        return None
    names = [f"the {n}" for n in order]
    if len(names) == 1:
        return f"Yes, as suggested. Assemble {names[0]}."
    return f"Yes, as suggested. Assemble {', then '.join(names)}, in that order."


class ConfirmingOperator(SimulatedOperator):
    """A :class:`SimulatedOperator` on a repeat product: confirms the memory's suggestions when
    they are all right (:func:`confirming_words`), else names the parts as before."""

    def words(self, detections: DetectionsFile) -> str:
        said = confirming_words(detections, self.truth(), self.order)
        if said is None:
            return super().words(detections)
        self._later = []
        return said
