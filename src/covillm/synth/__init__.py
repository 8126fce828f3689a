"""Synthetic scenes and operator words for benches, datasets and tests (never the runtime path).

:mod:`.scenes` builds detection files with ground truth; :mod:`.phrasing` words requests for
them with the original templates, and :mod:`.families` names those and eight more styles
(:data:`.families.FAMILIES`, built with :mod:`.wording`). Perception, grounding, planning,
camera and robot never import this package: generated words feed benches and tests, never the
product's own decisions.
"""
