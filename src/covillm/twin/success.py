"""Did a part end up in its slot? Judged from the physics state, never from the commands.

For a part with pose ``T_base_part`` (bottom centre, z along its axis) and its slot ``T_base_slot``
(opening, z up) the check computes, in the slot frame,

- lateral offset  ‖(x, y)‖ of the part's bottom centre      ≤ ``tol``;
- tilt            angle between the part's and the slot's z   ≤ ``tilt_max``;
- seating         |z − z_seat| ≤ ``depth_tol`` with z_seat = −hole depth for holes and 0 for
                  shafts (the gear rests on the gear plate);
- for rectangular pins, the heading of the part's long side matches the hole's (mod π).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from covillm.catalog import load_catalog
from covillm.geometry.transforms import invert
from covillm.twin.scene import TwinScene


@dataclass(frozen=True)
class SlotError:
    lateral: float  # m
    depth: float  # m, signed: below the seat is negative
    tilt: float  # rad
    heading: float  # rad, rectangular pins only (0 otherwise)


def slot_error(scene: TwinScene, part_name: str) -> SlotError:
    """Pose error of a part relative to its seat in its own slot."""
    catalog = load_catalog()
    part = catalog.get(part_name)
    slot = catalog.slot_of(part)
    T = invert(scene.slot_pose(slot.name)) @ scene.part_pose(part.name)
    seat = 0.0 if slot.kind == "shaft" else -catalog.board.hole_depth
    tilt = float(np.arccos(np.clip(T[2, 2], -1.0, 1.0)))
    heading = 0.0
    if part.category == "rectangular pin":
        a = float(np.arctan2(T[1, 0], T[0, 0]))
        heading = abs((a + np.pi / 2) % np.pi - np.pi / 2)
    return SlotError(lateral=float(np.hypot(T[0, 3], T[1, 3])), depth=float(T[2, 3] - seat),
                     tilt=tilt, heading=heading)


def part_in_slot(scene: TwinScene, part_name: str, tol: float = 0.001,
                 depth_tol: float = 0.002, tilt_max: float = np.radians(3.0)) -> bool:
    """True when the part sits in its slot within the tolerances (see module docstring)."""
    e = slot_error(scene, part_name)
    return (e.lateral <= tol and abs(e.depth) <= depth_tol and e.tilt <= tilt_max
            and e.heading <= np.radians(5.0))
