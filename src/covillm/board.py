"""The cell layout (``data/cell.toml``) and the task board's slot poses, for hardware and twin.

``data/cell.toml`` holds the nominal layout in the robot base frame (metres, radians): the table,
the NIST Task Board 1 plate pose and its riser, the gear plate, the staging rectangle and the
manufactured peg sizes. The twin builds its scene from it; the real cell uses it for the board's
pose until ``covillm calibrate board`` has measured one. It lives here, beside the catalog, so
real-cell code (calibration, cell, console) never imports the twin.

Frames: the plate frame has its origin at the plate's corner on its top face, x/y along the plate
edges, z up. A slot pose ``T_plate_slot`` has its origin on the slot axis at the top of the
opening (the plate top for holes; the gear plate's top face for shafts), z up, x along plate x:
``T_base_slot = T_base_plate · T_plate_slot``, with
``T_base_plate = [Rz(yaw) | (x0, y0, surface_z + riser + plate thickness)]``.
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, ValidationError

from covillm.catalog import Catalog, Slot, load_catalog
from covillm.config import CellConfig
from covillm.errors import ConfigError, CovillmError
from covillm.geometry.transforms import make_T, rotation_from_rpy


class BoardError(CovillmError):
    """A slot or layout asked of the task board does not exist."""


class _Layout(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TableLayout(_Layout):
    size: tuple[float, float, float]
    center: tuple[float, float]


class BoardLayout(_Layout):
    origin_xy: tuple[float, float]
    yaw: float
    riser: float
    gear_plate: tuple[float, float, float]
    gear_plate_center: tuple[float, float]
    gear_plate_yaw: float
    shaft_diameter: float
    shaft_height: float
    round_hole_facets: int


class StagingLayout(_Layout):
    center: tuple[float, float]
    size: tuple[float, float]
    spacing: float


class FitLayout(_Layout):
    round: dict[str, float]
    rect: dict[str, tuple[float, float]]
    chamfer: float
    gear_module: float
    gear_rim_inset: float
    pin_density: float
    gear_density: float


class CellLayout(_Layout):
    table: TableLayout
    board: BoardLayout
    staging: StagingLayout
    fit: FitLayout


@lru_cache(maxsize=1)
def load_cell_layout() -> CellLayout:
    """The cell layout shipped in ``data/cell.toml``."""
    ref = resources.files("covillm") / "data" / "cell.toml"
    try:
        return CellLayout.model_validate(tomllib.loads(ref.read_text()))
    except (tomllib.TOMLDecodeError, ValidationError) as exc:
        raise ConfigError(f"data/cell.toml is invalid: {exc}") from exc


def board_top_z(config: CellConfig, layout: CellLayout, catalog: Catalog) -> float:
    """Height of the plate's top face: ``surface_z + riser + plate thickness`` (m)."""
    return config.robot.surface_z + layout.board.riser + catalog.board.size[2]


def T_base_plate(config: CellConfig, layout: CellLayout | None = None,
                 catalog: Catalog | None = None) -> NDArray[np.float64]:
    """Nominal pose of the task-board plate frame (corner, top face) in the base frame."""
    layout = layout or load_cell_layout()
    catalog = catalog or load_catalog()
    b = layout.board
    return make_T(rotation_from_rpy(0.0, 0.0, b.yaw),
                  [b.origin_xy[0], b.origin_xy[1], board_top_z(config, layout, catalog)])


def find_slot(slot_name: str, catalog: Catalog | None = None) -> Slot:
    """The catalog slot called ``slot_name``; :class:`BoardError` if there is none."""
    catalog = catalog or load_catalog()
    try:
        return next(s for s in catalog.slots if s.name == slot_name)
    except StopIteration:
        raise BoardError(f"unknown slot {slot_name!r}") from None


def slot_pose_in_plate(slot: Slot, layout: CellLayout) -> NDArray[np.float64]:
    """``T_plate_slot``: holes open on the plate top; shafts seat on the gear plate's top."""
    z = layout.board.gear_plate[2] if slot.kind == "shaft" else 0.0
    return make_T(None, [slot.position[0], slot.position[1], z])


def slot_pose_base(slot_name: str, config: CellConfig) -> NDArray[np.float64]:
    """``T_base_slot`` from the data files alone (the nominal board pose; the same on hardware
    and in the twin)."""
    catalog = load_catalog()
    layout = load_cell_layout()
    slot = find_slot(slot_name, catalog)
    return T_base_plate(config, layout, catalog) @ slot_pose_in_plate(slot, layout)
