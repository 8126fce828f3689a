"""The component catalog (``data/catalog.toml``): parts, their sizes and their slots on the board.

The twin stages these parts, the grounder and planner name them, the executor inserts them: all
read this one file. Slot positions are in the task-board plate frame (metres).
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from covillm.errors import ConfigError, describe_validation

Category = Literal["gear", "circular pin", "rectangular pin"]
Size = Literal["small", "medium", "big"]


class Part(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    category: Category
    size: Size
    synonyms: tuple[str, ...] = ()
    grasp_width: float = Field(gt=0, le=0.084, description="gripper opening at grasp (m)")
    slot: str
    outer_diameter: float | None = None
    height: float | None = None
    bore: float | None = None
    teeth: int | None = None
    diameter: float | None = None
    section: tuple[float, float] | None = None
    length: float | None = None

    @property
    def footprint(self) -> tuple[float, float]:
        """Extent seen from above (m): pins stand upright, gears lie flat."""
        if self.category == "gear":
            assert self.outer_diameter is not None
            return (self.outer_diameter, self.outer_diameter)
        if self.category == "circular pin":
            assert self.diameter is not None
            return (self.diameter, self.diameter)
        assert self.section is not None
        return self.section

    @property
    def standing_height(self) -> float:
        """Height above the table as staged (m)."""
        value = self.height if self.category == "gear" else self.length
        assert value is not None
        return value


class Slot(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    kind: Literal["shaft", "round hole", "rectangular hole"]
    position: tuple[float, float]
    diameter: float | None = None
    section: tuple[float, float] | None = None


class Board(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    size: tuple[float, float, float]
    hole_depth: float


class Catalog(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    board: Board
    part: tuple[Part, ...]
    slot: tuple[Slot, ...]

    @model_validator(mode="after")
    def _consistent(self) -> Catalog:
        slots = {s.name for s in self.slot}
        names = [p.name for p in self.part]
        if len(set(names)) != len(names):
            raise ValueError("part names must be unique")
        for p in self.part:
            if p.slot not in slots:
                raise ValueError(f"part {p.name!r} targets unknown slot {p.slot!r}")
        return self

    @property
    def parts(self) -> tuple[Part, ...]:
        return self.part

    @property
    def slots(self) -> tuple[Slot, ...]:
        return self.slot

    def get(self, name: str) -> Part:
        """The part with this canonical name or synonym (case-insensitive)."""
        key = " ".join(name.lower().split())
        for p in self.part:
            if key == p.name or key in (s.lower() for s in p.synonyms):
                return p
        raise KeyError(name)

    def slot_of(self, part: Part | str) -> Slot:
        name = part.slot if isinstance(part, Part) else self.get(part).slot
        return next(s for s in self.slot if s.name == name)

    def names(self) -> list[str]:
        return [p.name for p in self.part]


def load_catalog_file(path: str | Path) -> Catalog:
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
        return Catalog.model_validate(data)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"catalog {path} is not readable TOML: {exc}") from exc
    except ValidationError as exc:
        raise ConfigError(f"catalog {path}: {describe_validation(exc)}") from exc


@lru_cache(maxsize=1)
def load_catalog() -> Catalog:
    """The catalog shipped with the package."""
    ref = resources.files("covillm") / "data" / "catalog.toml"
    with resources.as_file(ref) as path:
        return load_catalog_file(path)
