"""Synthetic scenes and operator words for benches, datasets and tests (never the runtime path).

:mod:`.scenes` builds detection files with ground truth; :mod:`.phrasing` words requests for
them, family by family (:data:`.phrasing.FAMILIES`). Perception, grounding, planning, camera and
robot never import this package: generated words feed benches and tests, never the product's own
decisions.
"""
