"""Synthetic scenes: parts scattered on the table, seen by a D435 400 mm above it.

A scene is what the localizer would report (a :class:`DetectionsFile`) plus the ground truth
(which detection is which part). Pixel areas follow the pinhole model: a part with footprint
``w × h`` (m) whose top is at depth ``z`` covers ``w·h·(f/z)²`` pixels (``π/4`` of that for round
parts). ``base_m`` comes from a fixed scan pose: the flange ``camera_height`` above the table,
looking straight down (roll π), camera frame = flange frame, so ``p_base = T_base_flange · p_cam``.
Ids are shuffled so that their order says nothing about position.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from covillm.catalog import Catalog, Part
from covillm.geometry.intrinsics import Intrinsics, d435_640x480
from covillm.geometry.transforms import T_from_xyz_rpy, transform_point
from covillm.perception.detections import Detection, DetectionsFile, FrameInfo

CAMERA_HEIGHT_M = 0.40
SCAN_XY = (0.40, 0.0)
LAYOUTS = ("scatter", "row", "column", "grid")

@dataclass(frozen=True)
class Scene:
    """Detections with their truth: ``truth[id]`` is the part at detection ``id``."""

    detections: DetectionsFile
    truth: dict[int, str]
    order: tuple[str, ...]

    def id_of(self, component: str) -> int:
        return next(i for i, c in self.truth.items() if c == component)

    def expected_steps(self) -> list[tuple[str, int]]:
        return [(c, self.id_of(c)) for c in self.order]


def T_base_flange_scan(camera_height: float = CAMERA_HEIGHT_M,
                       xy: tuple[float, float] = SCAN_XY) -> np.ndarray:
    """Flange straight above ``xy`` at ``camera_height``, pointing down (roll π)."""
    return T_from_xyz_rpy((xy[0], xy[1], camera_height), (math.pi, 0.0, 0.0))


def _pixel_size(part: Part, intr: Intrinsics, camera_height: float) -> tuple[float, float, float]:
    z = camera_height - part.standing_height
    w, h = part.footprint
    wp, hp = w * intr.fx / z, h * intr.fy / z
    area = wp * hp * (math.pi / 4 if part.category != "rectangular pin" else 1.0)
    return wp, hp, area


def build_scene(parts: Sequence[tuple[str, float, float]], catalog: Catalog,
                order: Sequence[str] | None = None, ids: Sequence[int] | None = None,
                intrinsics: Intrinsics | None = None,
                camera_height: float = CAMERA_HEIGHT_M) -> Scene:
    """A scene from ``(component, u, v)`` triples; ids 1..n in the given order unless ``ids``."""
    intr = intrinsics or d435_640x480()
    T = T_base_flange_scan(camera_height)
    ids = list(ids) if ids is not None else list(range(1, len(parts) + 1))
    dets = []
    truth = {}
    for det_id, (name, u, v) in zip(ids, parts, strict=True):
        part = catalog.get(name)
        wp, hp, area = _pixel_size(part, intr, camera_height)
        z = camera_height - part.standing_height
        p_cam = intr.deproject([[u, v]], [z])[0]
        base = transform_point(T, p_cam)
        dets.append(Detection(id=det_id, pixel=(float(u), float(v)), depth_m=z,
                              area_px=round(area, 1),
                              bbox_px=(max(1, round(wp)), max(1, round(hp))),
                              base_m=(float(base[0]), float(base[1]), float(base[2]))))
        truth[det_id] = part.name
    frame = FrameInfo(intrinsics=intr, depth_scale=intr.depth_scale,
                      surface_depth_m=camera_height, T_base_flange=T.tolist())
    dets.sort(key=lambda d: d.id)
    return Scene(DetectionsFile(frame=frame, detections=dets), truth,
                 tuple(order) if order is not None else tuple(p[0] for p in parts))


def _positions(rng: random.Random, n: int, layout: str, width: int, height: int,
               min_dist: float) -> list[tuple[float, float]]:
    margin = 50.0
    for _ in range(1000):
        if layout == "row":
            v0 = rng.uniform(margin, height - margin)
            us = sorted(rng.uniform(margin, width - margin) for _ in range(n))
            pts = [(u, v0 + rng.uniform(-8, 8)) for u in us]
        elif layout == "column":
            u0 = rng.uniform(margin, width - margin)
            vs = sorted(rng.uniform(margin, height - margin) for _ in range(n))
            pts = [(u0 + rng.uniform(-8, 8), v) for v in vs]
        elif layout == "grid":
            cols = 2 if n <= 4 else 3
            cells = [(c, r) for r in range(2) for c in range(cols)]
            rng.shuffle(cells)
            cu = rng.uniform(margin + 60, width - margin - 200)
            cv = rng.uniform(margin + 40, height - margin - 140)
            du, dv = rng.uniform(120, 200), rng.uniform(100, 140)
            pts = [(cu + c * du + rng.uniform(-6, 6), cv + r * dv + rng.uniform(-6, 6))
                   for c, r in cells[:n]]
        else:
            pts = [(rng.uniform(margin, width - margin), rng.uniform(margin, height - margin))
                   for _ in range(n)]
        if all(0 < u < width and 0 < v < height for u, v in pts) and all(
            math.hypot(a[0] - b[0], a[1] - b[1]) >= min_dist
            for i, a in enumerate(pts) for b in pts[i + 1:]
        ):
            return pts
    raise RuntimeError(f"could not place {n} parts in a {layout} layout")


def product_scene(rng: random.Random, case: int, product: int, catalog: Catalog,
                  layout: str | None = None) -> Scene:
    """A random layout of one of the paper's Table 1 products (its parts in assembly order)."""
    from covillm.products import get_product

    return random_scene(rng, 0, catalog, components=get_product(case, product).parts,
                        layout=layout)


def random_scene(rng: random.Random, n_parts: int, catalog: Catalog,
                 components: Sequence[str] | None = None, layout: str | None = None,
                 width: int = 640, height: int = 480) -> Scene:
    """``n_parts`` distinct catalog parts at random, non-overlapping pixel positions.

    ``components`` fixes which parts (and their assembly order); otherwise they are drawn from the
    catalog. Part centres stay ≥ 70 px apart (the biggest gear is ~65 px across at 0.4 m).
    """
    names = list(components) if components else rng.sample(catalog.names(), n_parts)
    layout = layout or rng.choice(LAYOUTS)
    if layout == "grid" and len(names) > 6:
        layout = "scatter"
    pts = _positions(rng, len(names), layout, width, height, min_dist=70.0)
    ids = list(range(1, len(names) + 1))
    rng.shuffle(ids)
    parts = [(n, u, v) for n, (u, v) in zip(names, pts, strict=True)]
    return build_scene(parts, catalog, order=names, ids=ids)
