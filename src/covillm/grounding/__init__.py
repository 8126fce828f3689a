"""Grounding: the operator's words → which detection is which catalog part, and in what order.

Deterministic and offline: :func:`ground` parses the messages (:mod:`.vocabulary`, :mod:`.grounder`)
against spatial facts of the detections (:mod:`.spatial`). :mod:`.scenes` and :mod:`.phrasing`
generate synthetic scenes and operator messages for benchmarks and fine-tuning data.
"""

from covillm.grounding.cues import Cues, Grounding, GroundingError, Issue
from covillm.grounding.grounder import Grounder, ground
from covillm.grounding.spatial import DetectionFacts, facts

__all__ = ["Cues", "DetectionFacts", "Grounder", "Grounding", "GroundingError", "Issue", "facts",
           "ground"]
