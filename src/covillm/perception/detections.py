"""The detections file: the contract between localization, the planner and the user.

``detections.json`` holds::

    {"frame": {"intrinsics": {...}, "depth_scale": s, "surface_depth_m": d_s,
               "T_base_flange": 4x4 | null},
     "detections": [{"id": 1, "pixel": [u, v], "depth_m": z, "area_px": A,
                     "bbox_px": [w, h], "base_m": [x, y, z] | null}, ...]}

Ids count from 1. ``base_m`` is present when the flange pose was known at capture time.
"""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from rich.table import Table

from covillm.errors import InputError, describe_validation
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import as_T


class Detection(BaseModel):
    """One localized part: image centroid, median depth, size, and base-frame position."""

    model_config = ConfigDict(extra="forbid")

    id: int = Field(ge=1)
    pixel: tuple[float, float]
    depth_m: float = Field(gt=0)
    area_px: float = Field(ge=0)
    bbox_px: tuple[int, int]
    base_m: tuple[float, float, float] | None = None


class FrameInfo(BaseModel):
    model_config = ConfigDict(extra="forbid")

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
    model_config = ConfigDict(extra="forbid")

    frame: FrameInfo
    detections: list[Detection]

    @model_validator(mode="after")
    def _unique_ids(self) -> DetectionsFile:
        ids = [d.id for d in self.detections]
        if len(set(ids)) != len(ids):
            raise ValueError("detection ids must be unique")
        return self

    def by_id(self, detection_id: int) -> Detection:
        for d in self.detections:
            if d.id == detection_id:
                return d
        raise KeyError(detection_id)


def write_detections(data: DetectionsFile, path: str | Path) -> Path:
    path = Path(path)
    path.write_text(json.dumps(data.model_dump(mode="json"), indent=2) + "\n")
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
    for column in ("id", "pixel u, v", "depth (m)", "area (px)", "bbox w×h", "base x, y, z (m)"):
        table.add_column(column, justify="right")
    for d in data.detections:
        base = "—" if d.base_m is None else ", ".join(f"{v:+.3f}" for v in d.base_m)
        table.add_row(
            str(d.id),
            f"{d.pixel[0]:.1f}, {d.pixel[1]:.1f}",
            f"{d.depth_m:.3f}",
            f"{d.area_px:.0f}",
            f"{d.bbox_px[0]}×{d.bbox_px[1]}",
            base,
        )
    return table
