"""Whether a detection is the size of the part the words name (words that contradict the layout).

The pinhole model: a pixel at depth ``Z`` spans ``Z/fx`` by ``Z/fy`` metres, so a blob of
``area_px`` pixels on a face at depth ``Z`` covers ``area_px · Z² / (fx · fy)`` square metres.
A part's top face covers ``w · h`` (rectangular pins) or ``π/4 · w · h`` (gears and round pins)
from the catalog's footprint. The check is relative, so the camera's scale cancels: "part 1 is
the small rectangular pin" where another detection is thirty times smaller than part 1 (smaller
than any catalog part could be) is a contradiction: asked, never planned. The tolerance
(:data:`SIZE_FACTOR`, a ratio either way) is wide, so contour noise never trips it. The
measured face itself must also be within :data:`ABSOLUTE_FACTOR` of the named part's face.
"""

from __future__ import annotations

import math

from covillm.catalog import Catalog, Part
from covillm.grounding.cues import Issue, IssueCode
from covillm.perception.detections import Detection, DetectionsFile

SIZE_FACTOR = 3.0
ABSOLUTE_FACTOR = 5.0
"""How far (a ratio either way) a detection's face may be from its named part's face, in m²: the
twin's pins show up to about 3× their top face (their sides are seen at the image edge)."""


def face_area_m2(part: Part) -> float:
    """The catalog part's top face, m²."""
    w, h = part.footprint
    return w * h * (1.0 if part.category == "rectangular pin" else math.pi / 4)


def seen_area_m2(det: Detection, detections: DetectionsFile) -> float:
    """The detection's face in m², from its pixel area and depth (pinhole model)."""
    intr = detections.frame.intrinsics
    return det.area_px * det.depth_m ** 2 / (intr.fx * intr.fy)


def size_ratio(det: Detection, part: Part, detections: DetectionsFile) -> float | None:
    """Seen over expected face area, or ``None`` when the detection carries no area."""
    if det.area_px <= 0:
        return None
    return seen_area_m2(det, detections) / face_area_m2(part)


def fits(det: Detection, part: Part, detections: DetectionsFile, catalog_faces: list[float],
         factor: float = SIZE_FACTOR) -> bool:
    """Whether ``det`` could be ``part`` by its size relative to the other detections.

    The camera's scale cancels: if ``det`` is ``part``, every other detection ``o`` is some
    catalog part, so ``seen(o) / seen(det)`` must lie within
    ``[min face / face(part), max face / face(part)]`` (widened by ``factor`` either way).
    """
    own = seen_area_m2(det, detections)
    if det.area_px <= 0 or own <= 0:
        return True
    face = face_area_m2(part)
    if not 1 / ABSOLUTE_FACTOR <= own / face <= ABSOLUTE_FACTOR:
        return False  # "the big circular pin is on the right", where a 42 mm gear lies
    lo, hi = min(catalog_faces) / face / factor, max(catalog_faces) / face * factor
    for o in detections.detections:
        if o.id == det.id or o.area_px <= 0:
            continue
        r = seen_area_m2(o, detections) / own
        if not lo <= r <= hi:
            return False
    return True


def misfits(said: list[tuple[str, int]], detections: DetectionsFile, catalog: Catalog,
            catalog_faces: list[float]) -> list[Issue]:
    """A question for each ``(name, detection id)`` the words said whose seen size does not fit
    that catalog part (:func:`fits`)."""
    return [Issue(IssueCode.CONTRADICTION,
                  f"You said part {det} is the {name}, but its size next to the other parts "
                  f"does not fit a {name}. Which part is the {name}?")
            for name, det in said
            if not fits(detections.by_id(det), catalog.get(name), detections, catalog_faces)]
