"""What the page shows, as plain JSON-able data: the detections list, the plan card, images.

Pure functions of the loop's data; the page (``static/``) draws them. The plan card gives, per
step, the part, the detection id (the overlay's number), the pick position in the base frame (mm)
and the target slot, and *which of the operator's words chose that part*: the planner's own
quotes where its reply carries them (the LLM planners' ``said``), else the clauses of the
operator's messages whose part names may denote that component
(:func:`covillm.grounding.naming.naming_clauses`, :func:`~covillm.grounding.naming.may_name`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.catalog import Catalog
from covillm.grounding.naming import may_name, naming_clauses
from covillm.perception.detections import DetectionsFile
from covillm.perception.overlay import colorize_height
from covillm.planning.plan import Plan, PlannerReply


def png(image: NDArray[np.uint8]) -> bytes:
    """PNG bytes of a BGR (or grey) ``uint8`` image."""
    ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:
        raise ValueError("cannot encode image as PNG")
    return bytes(buf)


def depth_view(depth: NDArray[np.uint16], depth_scale: float) -> NDArray[np.uint8]:
    """The raw camera view where there is no colour: depth (m) coloured near = red, far = blue
    over the frame's 2nd-98th percentile range; no depth black."""
    z = depth.astype(np.float64) * depth_scale
    valid = depth > 0
    if not valid.any():
        return np.zeros((*depth.shape, 3), np.uint8)
    lo, hi = np.percentile(z[valid], [2, 98])
    near = np.where(valid, hi - z, np.nan)
    return colorize_height(near, max(float(hi - lo), 1e-3))


def detections_rows(detections: DetectionsFile) -> list[dict[str, Any]]:
    """One row per detection: id, pixel, base-frame position (mm), size."""
    rows = []
    for d in detections.detections:
        base = None if d.base_m is None else [round(v * 1000, 1) for v in d.base_m]
        rows.append({"id": d.id, "pixel": [round(v) for v in d.pixel], "base_mm": base})
    return rows


def _quotes(reply: PlannerReply | None) -> dict[tuple[str, int], list[str]]:
    out: dict[tuple[str, int], list[str]] = {}
    if reply is None:
        return out
    for part in reply.parts:
        if part.said:
            out.setdefault((part.component, part.detection_id), []).append(part.said)
    for step in reply.steps:
        if step.said:
            out.setdefault((step.component, step.detection_id), []).append(step.said)
    return out


def chosen_by(component: str, messages: Sequence[str], catalog: Catalog) -> list[str]:
    """The clauses of the operator's messages that name a part and may mean ``component``."""
    found = []
    for text in messages:
        for b, e in naming_clauses(text, catalog):
            clause = text[b:e]
            if may_name(clause, component, catalog):
                found.append(clause)
    return found


def plan_card(
    plan: Plan, reply: PlannerReply | None, messages: Sequence[str], catalog: Catalog
) -> dict[str, Any]:
    """The plan as the card shows it (see the module's docstring)."""
    quotes = _quotes(reply)
    steps = []
    for s in plan.steps:
        words = quotes.get((s.component, s.detection_id)) or chosen_by(
            s.component, messages, catalog
        )
        pick = None if s.pick_base_m is None else [round(v * 1000, 1) for v in s.pick_base_m]
        steps.append(
            {
                "step": s.step,
                "component": s.component,
                "detection_id": s.detection_id,
                "pick_mm": pick,
                "target": s.target,
                "words": words,
            }
        )
    return {"steps": steps}
