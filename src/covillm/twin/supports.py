"""Twin scenes beyond one bare table: a raised platform, a kitting tray, parts staged touching.

Three scene kinds for benches and tests (:func:`support_scene`), each drawn from a seed:

``platform``
    a box top of 0.18 x 0.15 m whose top centre stands ``h`` ∈ [20, 80] mm above the table,
    tilted by ``t`` ∈ [0°, 5°] about a horizontal axis of random direction; about half the parts
    stand on its top (at least ``EDGE_M`` inside its edges, tilted with it), the others on the
    table beside it.
``tray``
    a kitting tray: a 3 mm floor of 0.20 x 0.15 m inside walls ``H`` ∈ [15, 30] mm high and 5 mm
    thick; about half the parts inside (``EDGE_M`` from the walls), the others beside it.
``touching``
    the bare table with parts in touching pairs: a gear against a pin, two pins side by side, a
    gear against a gear (their visible outlines 0.3 mm apart; the collision rims of the gears
    are 1 mm inside the pitch circle, so nothing is pushed apart), each part resting on the
    table from the start (:data:`TOUCH_DROP_M`), so that the pairs still touch once settled.

A part's start pose is its bottom-face centre and orientation; the support is a static fixture
(``extras`` of :func:`~covillm.twin.scene.build_scene`) that collides with the parts only.
The scene lies in the scan view, clear of the task board.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray

from covillm.catalog import Part, load_catalog
from covillm.config import CellConfig
from covillm.geometry.transforms import rotation_from_rpy
from covillm.twin.board_model import ENV_CONAFFINITY, ENV_CONTYPE
from covillm.twin.quat import mj_quat
from covillm.twin.scene import DROP, PartPose, TwinError, TwinScene
from covillm.twin.scene import build_scene as _build_scene

SceneKind = Literal["platform", "tray", "touching"]
SCENE_KINDS: tuple[SceneKind, ...] = ("platform", "tray", "touching")
EDGE_M = 0.018
"""Parts on a support keep this far inside its edges or walls (m)."""
GAP_M = 0.012
"""Free gap between parts that are not meant to touch (m)."""
TOUCH_GAP_M = 0.0003
"""Gap between the visible outlines of a touching pair (m)."""
TOUCH_DROP_M = 0.0
"""Touching pairs start resting on the table, not :data:`~covillm.twin.scene.DROP` above it:
landing from 0.5 mm, a gear's 12-box rim tips and walks (a lone small gear by 6.3 mm at some
yaws, none from 0 mm), off the part it was staged against."""
CENTER = (0.36, 0.13)
"""Support centre in the base frame (m), inside the scan view and clear of the board."""
BESIDE = ((0.20, 0.56), (0.235, 0.40))
"""Table strip beside the support for the other parts: x range, y range (m)."""


@dataclass(frozen=True)
class SupportSpec:
    """A static support: a tilted platform or a level tray, in the base frame (m, rad)."""

    kind: Literal["platform", "tray"]
    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    """Platform: its top centre above the table; tray: its walls' height."""
    tilt: float = 0.0
    tilt_yaw: float = 0.0
    """Direction of the tilt axis in the table plane."""
    floor: float = 0.003
    wall: float = 0.005

    @property
    def R(self) -> NDArray[np.float64]:
        """Orientation of the support's top (the tilt about the axis at ``tilt_yaw``)."""
        Rz = rotation_from_rpy(0.0, 0.0, self.tilt_yaw)
        return np.asarray(Rz @ rotation_from_rpy(self.tilt, 0.0, 0.0) @ Rz.T)

    def top_point(self, local: tuple[float, float], surface_z: float) -> NDArray[np.float64]:
        """The point at ``local`` (x, y in the top's own axes, from its centre) on the top a
        part stands on: the platform's top, or the tray's floor."""
        if self.kind == "tray":
            return np.array([self.center[0] + local[0], self.center[1] + local[1],
                             surface_z + self.floor])
        top = np.array([self.center[0], self.center[1], surface_z + self.height])
        return top + self.R @ np.array([local[0], local[1], 0.0])

    def add_to(self, spec: mujoco.MjSpec, surface_z: float) -> None:
        """The support's geoms, static, in the world body."""
        env = {"contype": ENV_CONTYPE, "conaffinity": ENV_CONAFFINITY, "group": 0,
               "friction": [1.0, 0.05, 0.01], "condim": 6, "rgba": [0.45, 0.5, 0.42, 1]}
        sx, sy = self.size
        if self.kind == "platform":
            depth = self.height + 0.03  # reaches below the table wherever it is tilted
            centre = self.top_point((0.0, 0.0), surface_z) - self.R @ np.array([0, 0, depth / 2])
            spec.worldbody.add_geom(name="support_platform", type=mujoco.mjtGeom.mjGEOM_BOX,
                                    size=[sx / 2, sy / 2, depth / 2], pos=centre.tolist(),
                                    quat=mj_quat(self.R).tolist(), **env)
            return
        cx, cy = self.center
        spec.worldbody.add_geom(name="support_tray_floor", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[sx / 2, sy / 2, self.floor / 2],
                                pos=[cx, cy, surface_z + self.floor / 2], **env)
        t, h = self.wall, self.height
        for i, (dx, dy, hx, hy) in enumerate((
            ((sx + t) / 2, 0.0, t / 2, sy / 2 + t), (-(sx + t) / 2, 0.0, t / 2, sy / 2 + t),
            (0.0, (sy + t) / 2, sx / 2, t / 2), (0.0, -(sy + t) / 2, sx / 2, t / 2),
        )):
            spec.worldbody.add_geom(name=f"support_tray_wall_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                    size=[hx, hy, h / 2], pos=[cx + dx, cy + dy, surface_z + h / 2],
                                    **env)


@dataclass
class SupportScene:
    """A staged scene: the parts, their start poses, the support (if any) and the pairs."""

    kind: SceneKind
    parts: tuple[str, ...]
    poses: list[PartPose]
    support: SupportSpec | None = None
    on_support: frozenset[str] = frozenset()
    touching: list[tuple[str, str]] = field(default_factory=list)

    def build(self, seed: int, config: CellConfig | None = None) -> TwinScene:
        """The compiled twin scene (parts at :attr:`poses`, the support added)."""
        config = config or CellConfig()
        support = self.support
        extras = None if support is None else (
            lambda spec: support.add_to(spec, config.robot.surface_z))
        drop = TOUCH_DROP_M if self.kind == "touching" else DROP
        return _build_scene(self.parts, seed, config, poses=self.poses, fixtures=extras,
                            drop=drop)


def _radius(part: Part) -> float:
    """Radius of the circle around a part's footprint (m)."""
    fx, fy = part.footprint
    return float(np.hypot(fx, fy)) / 2 if part.category == "rectangular pin" else fx / 2


def _yaw(part: Part, rng: np.random.Generator) -> float:
    return 0.0 if part.category == "rectangular pin" else float(rng.uniform(-np.pi, np.pi))


def _scatter(parts: Sequence[Part], box: tuple[tuple[float, float], tuple[float, float]],
             rng: np.random.Generator, taken: list[tuple[float, float, float]]
             ) -> list[tuple[float, float]]:
    """Non-overlapping centres (``GAP_M`` apart) inside ``box`` (x range, y range), largest
    part first (returned in the order of ``parts``)."""
    out: dict[int, tuple[float, float]] = {}
    for i in sorted(range(len(parts)), key=lambda k: -_radius(parts[k])):
        part = parts[i]
        r = _radius(part)
        (x0, x1), (y0, y1) = box
        for _ in range(5000):
            x, y = rng.uniform(x0 + r, x1 - r), rng.uniform(y0 + r, y1 - r)
            if all(np.hypot(x - px, y - py) >= r + pr + GAP_M for px, py, pr in taken):
                break
        else:
            raise TwinError(f"cannot place {part.name} without overlap")
        taken.append((x, y, r))
        out[i] = (float(x), float(y))
    return [out[i] for i in range(len(parts))]


def random_support(kind: Literal["platform", "tray"], rng: np.random.Generator) -> SupportSpec:
    if kind == "platform":
        return SupportSpec("platform", CENTER, (0.18, 0.15), float(rng.uniform(0.020, 0.080)),
                           float(np.radians(rng.uniform(0.0, 5.0))),
                           float(rng.uniform(-np.pi, np.pi)))
    return SupportSpec("tray", CENTER, (0.20, 0.15), float(rng.uniform(0.015, 0.030)))


def _on_and_beside(parts: Sequence[Part], support: SupportSpec, rng: np.random.Generator,
                   surface_z: float) -> tuple[list[PartPose], frozenset[str]]:
    order = list(rng.permutation(len(parts)))
    n_on = (len(parts) + 1) // 2
    on = [parts[i] for i in order[:n_on]]
    beside = [parts[i] for i in order[n_on:]]
    hx, hy = support.size[0] / 2 - EDGE_M, support.size[1] / 2 - EDGE_M
    local = _scatter(on, ((-hx, hx), (-hy, hy)), rng, [])
    poses: dict[str, PartPose] = {}
    for part, xy in zip(on, local, strict=True):
        R = support.R @ rotation_from_rpy(0.0, 0.0, _yaw(part, rng))
        poses[part.name] = (support.top_point(xy, surface_z).tolist(), mj_quat(R).tolist())
    for part, (x, y) in zip(beside, _scatter(beside, BESIDE, rng, []), strict=True):
        R = rotation_from_rpy(0.0, 0.0, _yaw(part, rng))
        poses[part.name] = ([x, y, surface_z], mj_quat(R).tolist())
    return [poses[p.name] for p in parts], frozenset(p.name for p in on)


_PAIRS = (("gear", "circular pin"), ("circular pin", "circular pin"),
          ("gear", "gear"), ("rectangular pin", "circular pin"))


def _touching(parts: Sequence[Part], rng: np.random.Generator, surface_z: float
              ) -> tuple[list[PartPose], list[tuple[str, str]]]:
    """Pairs of the listed kinds, each pair's outlines ``TOUCH_GAP_M`` apart along a random
    direction (a rectangular pin's half-length along base x, as it is staged), the rest alone."""
    free = list(parts)
    pairs: list[tuple[Part, Part]] = []
    for a_kind, b_kind in _PAIRS:
        a = next((p for p in free if p.category == a_kind), None)
        b = next((p for p in free if p.category == b_kind and p is not a), None)
        if a is not None and b is not None:
            pairs.append((a, b))
            free = [p for p in free if p is not a and p is not b]
    taken: list[tuple[float, float, float]] = []
    poses: dict[str, PartPose] = {}
    box = ((0.24, 0.52), (0.07, 0.33))
    for a, b in pairs:
        ang = 0.0 if "rectangular pin" in (a.category, b.category) else rng.uniform(-np.pi, np.pi)
        reach = [p.footprint[0] / 2 for p in (a, b)]  # along base x for a staged rect pin
        d = reach[0] + reach[1] + TOUCH_GAP_M
        span = d / 2 + max(_radius(a), _radius(b))
        for _ in range(5000):
            cx = rng.uniform(box[0][0] + span, box[0][1] - span)
            cy = rng.uniform(box[1][0] + span, box[1][1] - span)
            if all(np.hypot(cx - px, cy - py) >= span + pr + GAP_M for px, py, pr in taken):
                break
        else:
            raise TwinError("cannot place the touching pairs")
        taken.append((cx, cy, span))
        u = np.array([np.cos(ang), np.sin(ang)])
        for part, sign in ((a, -1.0), (b, 1.0)):
            off = (d / 2) * sign
            x, y = cx + off * u[0], cy + off * u[1]
            R = rotation_from_rpy(0.0, 0.0, _yaw(part, rng))
            poses[part.name] = ([float(x), float(y), surface_z], mj_quat(R).tolist())
    for part, (x, y) in zip(free, _scatter(free, box, rng, taken), strict=True):
        poses[part.name] = ([x, y, surface_z], mj_quat(rotation_from_rpy(0, 0, _yaw(part, rng))
                                                     ).tolist())
    return [poses[p.name] for p in parts], [(a.name, b.name) for a, b in pairs]


def support_scene(kind: SceneKind, seed: int, parts: Sequence[str] | None = None,
                  config: CellConfig | None = None) -> SupportScene:
    """A scene of ``kind`` with ``parts`` (default: the whole catalog), drawn from ``seed``."""
    config = config or CellConfig()
    catalog = load_catalog()
    names = list(parts) if parts is not None else list(catalog.names())
    chosen = [catalog.get(n) for n in names]
    rng = np.random.default_rng(seed)
    zs = config.robot.surface_z
    if kind == "touching":
        poses, pairs = _touching(chosen, rng, zs)
        return SupportScene(kind, tuple(p.name for p in chosen), poses, touching=pairs)
    if kind not in ("platform", "tray"):
        raise TwinError(f"unknown scene kind {kind!r}; known: {', '.join(SCENE_KINDS)}")
    support = random_support(kind, rng)
    poses, on = _on_and_beside(chosen, support, rng, zs)
    return SupportScene(kind, tuple(p.name for p in chosen), poses, support, on)
