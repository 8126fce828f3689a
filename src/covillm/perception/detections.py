"""The detections file: the contract between localization, the planner and the user.

``detections.json`` holds::

    {"frame": {"intrinsics": {...}, "depth_scale": s, "surface_depth_m": d_s,
               "T_base_flange": 4x4 | null},
     "detections": [{"id": 1, "pixel": [u, v], "depth_m": z, "area_px": A,
                     "bbox_px": [w, h], "base_m": [x, y, z] | null}, ...]}

Ids count from 1. ``base_m`` is present when the flange pose was known at capture time.

Optional, written only when there is something to say (a file without them reads as before):

- ``supports``: raised supports (platforms, trays) found under or beside the parts, each
  ``{"id", "kind": "platform" | "tray", "pixel", "bbox_px": [x, y, w, h], "area_m2",
  "height_m" (above the table), "tilt_deg", "plane": [n_x, n_y, n_z, c] (camera frame)}``;
  a support is never a detection;
- per detection ``support_id`` (the support it lies on) and ``suggestion`` (``{"name",
  "confidence"}``, what the memory of components says it looks like; never a classification).

Every number must be finite and every pixel inside the frame: ``0 ≤ u < width``,
``0 ≤ v < height`` of the intrinsics.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from rich.table import Table

from covillm.errors import InputError, describe_validation
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import as_T

_STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
OPTIONAL_FIELDS = ("support_id", "suggestion")
"""Detection fields left out of the file when unset (files without them read as before)."""


class Suggestion(BaseModel):
    """What the memory of components says a detection looks like, with a confidence."""

    model_config = _STRICT

    name: str = Field(min_length=1)
    confidence: float = Field(ge=0.0, le=1.0)


class Detection(BaseModel):
    """One localized part: image centroid, median depth, size, and base-frame position."""

    model_config = _STRICT

    id: int = Field(ge=1)
    pixel: tuple[float, float]
    depth_m: float = Field(gt=0)
    area_px: float = Field(ge=0)
    bbox_px: tuple[int, int]
    base_m: tuple[float, float, float] | None = None
    support_id: int | None = Field(None, ge=1)
    suggestion: Suggestion | None = None


class SupportInfo(BaseModel):
    """A raised support as listed in the file (see module docs)."""

    model_config = _STRICT

    id: int = Field(ge=1)
    kind: Literal["platform", "tray"]
    pixel: tuple[float, float]
    bbox_px: tuple[int, int, int, int]
    area_m2: float = Field(gt=0)
    height_m: float
    tilt_deg: float
    plane: tuple[float, float, float, float]


class FrameInfo(BaseModel):
    model_config = _STRICT

    intrinsics: Intrinsics
    depth_scale: float = Field(gt=0)
    surface_depth_m: float
    T_base_flange: list[list[float]] | None = None

    @field_validator("T_base_flange")
    @classmethod
    def _rigid(cls, value: list[list[float]] | None) -> list[list[float]] | None:
        if value is not None:
            as_T(value, "T_base_flange")
        return value


class DetectionsFile(BaseModel):
    model_config = _STRICT

    frame: FrameInfo
    detections: list[Detection]
    supports: list[SupportInfo] = Field(default_factory=list)

    @model_validator(mode="after")
    def _unique_ids(self) -> DetectionsFile:
        ids = [d.id for d in self.detections]
        if len(set(ids)) != len(ids):
            raise ValueError("detection ids must be unique")
        w, h = self.frame.intrinsics.width, self.frame.intrinsics.height
        for d in self.detections:
            u, v = d.pixel
            if not (0 <= u < w and 0 <= v < h):
                raise ValueError(
                    f"detection {d.id}: pixel ({u:g}, {v:g}) lies outside the {w}x{h} frame"
                )
        known = {s.id for s in self.supports}
        for d in self.detections:
            if d.support_id is not None and d.support_id not in known:
                raise ValueError(f"detection {d.id}: support_id {d.support_id} is not listed")
        return self

    def by_id(self, detection_id: int) -> Detection:
        for d in self.detections:
            if d.id == detection_id:
                return d
        raise KeyError(detection_id)


def to_json(data: DetectionsFile) -> dict[str, Any]:
    """The file's JSON object, the optional fields left out where unset."""
    out = data.model_dump(mode="json")
    for d in out["detections"]:
        for key in OPTIONAL_FIELDS:
            if d.get(key) is None:
                d.pop(key, None)
    if not out["supports"]:
        del out["supports"]
    return out


def write_detections(data: DetectionsFile, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(to_json(data), indent=2) + "\n")
    return path


def read_detections(path: str | Path) -> DetectionsFile:
    """Read and validate a detections file; any problem is one :class:`InputError` line."""
    path = Path(path)
    try:
        raw = json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise InputError(f"detections file not found: {path}") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"detections file {path} is not readable JSON: {exc}") from exc
    try:
        return DetectionsFile.model_validate(raw)
    except ValidationError as exc:
        raise InputError(f"detections file {path}: {describe_validation(exc, 'file')}") from exc


def detections_table(data: DetectionsFile, title: str | None = None) -> Table:
    """The detections as a rich table (ids as drawn on the overlay), for the terminal."""
    table = Table(
        title=title or f"{len(data.detections)} parts · surface {data.frame.surface_depth_m:.3f} m"
    )
    columns = ["id", "pixel u, v", "depth (m)", "area (px)", "bbox w×h", "base x, y, z (m)"]
    on_support = any(d.support_id is not None for d in data.detections)
    suggested = any(d.suggestion is not None for d in data.detections)
    columns += ["on"] * on_support + ["looks like"] * suggested
    for column in columns:
        table.add_column(column, justify="right")
    for d in data.detections:
        base = "—" if d.base_m is None else ", ".join(f"{v:+.3f}" for v in d.base_m)
        row = [
            str(d.id),
            f"{d.pixel[0]:.1f}, {d.pixel[1]:.1f}",
            f"{d.depth_m:.3f}",
            f"{d.area_px:.0f}",
            f"{d.bbox_px[0]}×{d.bbox_px[1]}",
            base,
        ]
        if on_support:
            row.append("table" if d.support_id is None else f"support {d.support_id}")
        if suggested:
            row.append(suggestion_text(d))
        table.add_row(*row)
    if data.supports:
        table.caption = "supports (never parts): " + "; ".join(
            f"{s.id}: {s.kind} {s.height_m * 1000:.0f} mm high, tilted {s.tilt_deg:.1f}°"
            for s in data.supports
        )
    return table


def suggestion_text(d: Detection) -> str:
    """``"small gear (0.97)"``, or ``"—"`` without a suggestion."""
    if d.suggestion is None:
        return "—"
    return f"{d.suggestion.name} ({d.suggestion.confidence:.2f})"
