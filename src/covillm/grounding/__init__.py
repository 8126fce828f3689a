"""Grounding: the operator's words → which detection is which catalog part, and in what order.

Deterministic and offline: :func:`ground` reads the messages into the typed language of
:mod:`.language` (:mod:`.vocabulary` → :mod:`.segment` → :mod:`.parse` with the lark grammar of
:mod:`.grammar`), resolves the references over the spatial facts of the detections
(:mod:`.resolve`, :mod:`.spatial`), orders them (:mod:`.order`) and asks back
(:mod:`.questions`) where the words do not fix a plan. Synthetic scenes and words live in
:mod:`covillm.synth`, outside the runtime path.
"""

from covillm.grounding.cues import Cues, Grounding, GroundingError, Issue
from covillm.grounding.grounder import Grounder, ground
from covillm.grounding.spatial import DetectionFacts, facts

__all__ = ["Cues", "DetectionFacts", "Grounder", "Grounding", "GroundingError", "Issue", "facts",
           "ground"]
