"""The NIST Task Board 1 in the twin: plate, riser, hole cavities, gear plate and shafts.

The plate (384 × 384 × 9 mm) rests on a 16 mm riser; plate and riser are tiled with boxes around
each hole's cavity (:func:`tile`), so a hole is empty space with walls and a floor 23 mm below
the plate top. Rectangular holes are box cavities; round holes are prisms of
``round_hole_facets`` faces tangent to the hole circle (faces at ``r``, each ``r/2`` thick, so
the cavity is never narrower than the hole and the walls reach the cutout's corners at
``r·√2``). The gear plate carries capsule shafts (rounded tips guide the 10 mm bores). All
geoms are static, in the board body at ``T_base_plate``, and collide with the parts only.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import mujoco
import numpy as np

from covillm.board import CellLayout, T_base_plate
from covillm.catalog import Catalog
from covillm.config import CellConfig
from covillm.geometry.transforms import rotation_from_rpy
from covillm.twin.quat import mj_quat

ENV_CONTYPE, ENV_CONAFFINITY = 1, 2 | 8
"""Collision bits of the static cell (table, board, fixtures): they collide with parts only."""


def tile(width: float, height: float,
          holes: Sequence[tuple[float, float, float, float]]) -> list[tuple[float, ...]]:
    """Cover [0,w]×[0,h] minus axis-aligned hole rectangles with boxes (x0, y0, x1, y1).

    Grid decomposition on every hole edge, cells outside all holes, merged along x per row.
    """
    xs = sorted({0.0, width, *(v for r in holes for v in (r[0], r[2]))})
    ys = sorted({0.0, height, *(v for r in holes for v in (r[1], r[3]))})
    boxes: list[tuple[float, ...]] = []
    for y0, y1 in itertools.pairwise(ys):
        run: list[float] | None = None
        for x0, x1 in itertools.pairwise(xs):
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            free = not any(r[0] < cx < r[2] and r[1] < cy < r[3] for r in holes)
            if free and run is None:
                run = [x0, x1]
            elif free and run is not None:
                run[1] = x1
            elif run is not None:
                boxes.append((run[0], y0, run[1], y1))
                run = None
        if run is not None:
            boxes.append((run[0], y0, run[1], y1))
    return boxes


def add_board(spec: mujoco.MjSpec, config: CellConfig, layout: CellLayout,
               catalog: Catalog) -> None:
    T = T_base_plate(config, layout, catalog)
    board = spec.worldbody.add_body(name="task_board", pos=T[:3, 3], quat=mj_quat(T[:3, :3]))
    w, h, t = catalog.board.size
    riser = layout.board.riser
    depth = catalog.board.hole_depth
    env = {"contype": ENV_CONTYPE, "conaffinity": ENV_CONAFFINITY, "group": 0}
    holes: list[tuple[float, float, float, float]] = []
    for slot in catalog.slots:
        x, y = slot.position
        if slot.kind == "rectangular hole":
            assert slot.section is not None
            hx, hy = slot.section[0] / 2, slot.section[1] / 2
        elif slot.kind == "round hole":
            assert slot.diameter is not None
            hx = hy = slot.diameter / 2
        else:
            continue
        holes.append((x - hx, y - hy, x + hx, y + hy))
    for layer, z0, z1, rgba in (("plate", -t, 0.0, [0.55, 0.6, 0.68, 1]),
                                 ("riser", -t - riser, -t, [0.3, 0.3, 0.3, 1])):
        for j, (x0, y0, x1, y1) in enumerate(tile(w, h, holes)):
            board.add_geom(name=f"board_{layer}_{j}", type=mujoco.mjtGeom.mjGEOM_BOX,
                           size=[(x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2],
                           pos=[(x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2], rgba=rgba, **env)
    n = layout.board.round_hole_facets
    for slot in catalog.slots:
        x, y = slot.position
        if slot.kind == "shaft":
            continue
        (x0, y0, x1, y1) = next(r for r in holes if abs((r[0] + r[2]) / 2 - x) < 1e-9
                                and abs((r[1] + r[3]) / 2 - y) < 1e-9)
        floor = -t - riser
        board.add_geom(name=f"{slot.name}_floor", type=mujoco.mjtGeom.mjGEOM_BOX,
                       size=[(x1 - x0) / 2, (y1 - y0) / 2, (-depth - floor) / 2],
                       pos=[x, y, (floor - depth) / 2], rgba=[0.2, 0.2, 0.2, 1], **env)
        if slot.kind == "round hole":
            assert slot.diameter is not None
            r = slot.diameter / 2
            thick = 0.5 * r  # reaches the cutout's corners (r·√2) from the faces at r
            half_len = 0.35 * r
            for i in range(n):
                a = 2 * np.pi * i / n
                c = r + thick / 2
                board.add_geom(name=f"{slot.name}_wall_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                               size=[thick / 2, half_len, depth / 2],
                               pos=[x + c * np.cos(a), y + c * np.sin(a), -depth / 2],
                               quat=mj_quat(rotation_from_rpy(0, 0, a)),
                               rgba=[0.55, 0.6, 0.68, 1], **env)
    # Gear plate and shafts.
    b = layout.board
    gx, gy = b.gear_plate_center
    board.add_geom(name="gear_plate", type=mujoco.mjtGeom.mjGEOM_BOX,
                        size=[b.gear_plate[0] / 2, b.gear_plate[1] / 2, b.gear_plate[2] / 2],
                        pos=[gx, gy, b.gear_plate[2] / 2],
                        quat=mj_quat(rotation_from_rpy(0, 0, b.gear_plate_yaw)),
                   rgba=[0.7, 0.7, 0.72, 1], **env)
    rs = b.shaft_diameter / 2
    for slot in catalog.slots:
        if slot.kind != "shaft":
            continue
        x, y = slot.position
        board.add_geom(name=f"{slot.name}_shaft", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                       size=[rs, 0, 0],
                       fromto=[x, y, b.gear_plate[2], x, y, b.gear_plate[2] + b.shaft_height - rs],
                       rgba=[0.8, 0.8, 0.8, 1], **env)
