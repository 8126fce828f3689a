"""The twin's cell: table, NIST Task Board 1, staged parts, the xArm 6 and the D435's mount.

``build_scene(parts, seed)`` composes one MuJoCo model with :class:`mujoco.MjSpec` from three data
files: the catalog (parts and slots in the plate frame), ``data/cell.toml`` (board pose, staging
rectangle, manufactured peg sizes) and the cell config (surface height, camera mount).

Geometry:
- the background surface (table top) is the plane z = ``robot.surface_z`` of the base frame,
  which is the MuJoCo world frame; the arm's base sits at the origin;
- the board (plate on its riser, hole cavities, gear plate and shafts) is built by
  :mod:`covillm.twin.board_model`;
- pegs are convex meshes with a chamfered tip; gears are rings of boxes (collision rim 1 mm inside
  the pitch circle, a visual rim at the outer diameter).

Frames: a part body's origin is the centre of its bottom face, z along its axis. A slot pose
``T_base_slot`` has its origin on the slot axis at the top of the opening (hole mouth on the plate
top face, or the gear plate's top face for shafts: the gear's seat), z up, x along the plate x.

Parts are staged inside the ``[staging]`` rectangle, which lies in the scan view and away from
the board: pins standing, gears flat, at non-overlapping positions drawn from the seed.
Rectangular pins are staged with their long side along base x (the grasp closes along base y);
round parts get a random yaw.

The scene has a world camera ``d435`` (fixed mode) that the depth sensor re-poses each frame, and
a site ``camera_optical`` on the flange at ``T_flange_camera`` (RealSense optical frame: +z out of
the lens, +x right, +y down). Geom groups: 0 cell and parts, 2 robot, 3 collision-only rims.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from covillm.board import (
    BoardError,
    CellLayout,
    T_base_plate,
    load_cell_layout,
    slot_pose_base,
)
from covillm.catalog import Part, load_catalog
from covillm.config import CellConfig
from covillm.errors import CovillmError
from covillm.geometry.transforms import make_T, rotation_from_rpy
from covillm.twin import xarm6
from covillm.twin.board_model import ENV_CONAFFINITY, ENV_CONTYPE, add_board
from covillm.twin.grasp import add_grasp_welds, body_name
from covillm.twin.quat import mj_quat

PART_CONTYPE, PART_CONAFFINITY = 2, 1 | 2 | 4 | 8
ROBOT_SITE_GROUP = 2
DROP = 0.0005  # parts start this far above the surface and settle for SETTLE_S before use
SETTLE_S = 0.3
HOME_Q = (0.0, -0.601, -0.503, 0.0, 1.104, 0.0)  # flange at (0.3, 0, 0.35) m, pointing down


class TwinError(CovillmError):
    """The twin could not build or run a scene as asked."""


def optical_to_camera_quat(R_base_optical: NDArray[np.float64]) -> NDArray[np.float64]:
    """MuJoCo camera quaternion for an optical frame (MuJoCo cameras look along −z, y up)."""
    return mj_quat(np.asarray(R_base_optical) @ np.diag([1.0, -1.0, -1.0]))


# --------------------------------------------------------------------------- parts


def _pin_vertices(part: Part, layout: CellLayout) -> NDArray[np.float64]:
    """Convex hull points of a peg, bottom face at z = 0, chamfered tip."""
    c = layout.fit.chamfer
    assert part.length is not None
    L = part.length
    if part.category == "circular pin":
        r = layout.fit.round[part.name] / 2
        a = np.linspace(0, 2 * np.pi, 32, endpoint=False)
        ring = np.stack([np.cos(a), np.sin(a)], axis=1)
        pts = [np.column_stack([ring * rr, np.full(len(a), z)])
               for rr, z in ((r - c, 0.0), (r, c), (r, L))]
        return np.concatenate(pts)
    sx, sy = layout.fit.rect[part.name]
    hx, hy = sx / 2, sy / 2
    corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=float)
    pts = [np.column_stack([corners * [hx - dx, hy - dy], np.full(4, z)])
           for dx, dy, z in ((c, c, 0.0), (0, 0, c), (0, 0, L))]
    return np.concatenate(pts)


def _add_gear(body: mujoco.MjsBody, part: Part, layout: CellLayout) -> None:
    assert part.teeth is not None and part.height is not None and part.bore is not None
    assert part.outer_diameter is not None
    n = 12
    rb = part.bore / 2
    h = part.height
    for kind, ro in (("rim", layout.fit.gear_module * part.teeth / 2 - layout.fit.gear_rim_inset),
                     ("look", part.outer_diameter / 2)):
        collide = kind == "rim"
        for i in range(n):
            a = 2 * np.pi * i / n
            c = (rb + ro) / 2
            body.add_geom(
                name=f"{body.name}_{kind}_{i}", type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[(ro - rb) / 2, ro * np.tan(np.pi / n), h / 2],
                pos=[c * np.cos(a), c * np.sin(a), h / 2],
                quat=mj_quat(rotation_from_rpy(0, 0, a)),
                contype=PART_CONTYPE if collide else 0,
                conaffinity=PART_CONAFFINITY if collide else 0,
                group=3 if collide else 0,
                density=layout.fit.gear_density if collide else 0.0,
                condim=4, friction=[1.0, 0.02, 0.002],
                rgba=[0.85, 0.65, 0.2, 1],
            )


def _stage(parts: Sequence[Part], seed: int,
           layout: CellLayout) -> list[tuple[float, float, float]]:
    """Random non-overlapping (x, y, yaw) inside the staging rectangle."""
    rng = np.random.default_rng(seed)
    st = layout.staging
    placed: list[tuple[float, float, float, float]] = []
    out: list[tuple[float, float, float]] = []
    for part in parts:
        fx, fy = part.footprint
        radius = float(np.hypot(fx, fy)) / 2 if part.category == "rectangular pin" else fx / 2
        hx, hy = st.size[0] / 2 - radius, st.size[1] / 2 - radius
        for _ in range(5000):
            x = st.center[0] + rng.uniform(-hx, hx)
            y = st.center[1] + rng.uniform(-hy, hy)
            if all(np.hypot(x - px, y - py) >= radius + pr + st.spacing
                   for px, py, pr, _ in placed):
                break
        else:
            raise TwinError(f"could not stage {len(parts)} parts without overlap (seed {seed})")
        yaw = 0.0 if part.category == "rectangular pin" else float(rng.uniform(-np.pi, np.pi))
        placed.append((x, y, radius, yaw))
        out.append((float(x), float(y), yaw))
    return out


# --------------------------------------------------------------------------- scene


@dataclass
class TwinScene:
    """A compiled twin cell. The base frame is the MuJoCo world frame."""

    model: mujoco.MjModel
    data: mujoco.MjData
    config: CellConfig
    parts: tuple[str, ...]
    seed: int
    layout: CellLayout = field(default_factory=load_cell_layout)

    def part_body(self, name: str) -> int:
        """MuJoCo body id of a staged part (catalog name or synonym)."""
        try:
            canonical = name if name in self.parts else load_catalog().get(name).name
        except KeyError:
            canonical = name
        if canonical not in self.parts:
            raise TwinError(f"part {name!r} is not in this scene (has: {', '.join(self.parts)})")
        return int(self.model.body(body_name(canonical)).id)

    def part_pose(self, name: str) -> NDArray[np.float64]:
        """``T_base_part`` from the simulation state (origin at the part's bottom centre)."""
        b = self.part_body(name)
        return make_T(self.data.xmat[b].reshape(3, 3), self.data.xpos[b])

    def slot_pose(self, slot_name: str) -> NDArray[np.float64]:
        """``T_base_slot`` (top of the slot opening; a shaft's seat on the gear plate)."""
        try:
            return slot_pose_base(slot_name, self.config)
        except BoardError as exc:
            raise TwinError(str(exc)) from exc

    @property
    def T_base_plate(self) -> NDArray[np.float64]:
        return T_base_plate(self.config, self.layout)


PartPose = tuple[Sequence[float], Sequence[float]]
"""A part's start pose: bottom-face centre ``(x, y, z)`` (m) and quaternion ``(w, x, y, z)``."""


def build_spec(parts: Sequence[str], seed: int, config: CellConfig | None = None,
               poses: Sequence[PartPose] | None = None,
               extras: Callable[[mujoco.MjSpec], None] | None = None,
               drop: float = DROP) -> mujoco.MjSpec:
    """The uncompiled scene (see :func:`build_scene`); ``poses`` (one per part) replace the
    staging drawn from ``seed``, ``extras`` adds fixtures (a platform, a tray) to the spec;
    each part starts ``drop`` above its pose."""
    config = config or CellConfig()
    catalog = load_catalog()
    layout = load_cell_layout()
    chosen: list[Part] = []
    for name in parts:
        try:
            part = catalog.get(name)
        except KeyError:
            raise TwinError(f"unknown part {name!r}; known: {', '.join(catalog.names())}") from None
        if part in chosen:
            raise TwinError(f"part {part.name!r} named twice: each part appears at most once")
        chosen.append(part)

    spec = mujoco.MjSpec()
    spec.modelname = "covillm_cell"
    spec.compiler.degree = False
    spec.option.timestep = 0.002
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 5.0
    spec.option.iterations = 50
    spec.option.ls_iterations = 20
    # Resting parts fall asleep (no collision or solver work) and wake on contact.
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.worldbody.add_light(name="sun", pos=[0.3, 0.0, 2.0], dir=[0, 0, -1])
    zs = config.robot.surface_z
    tl = layout.table
    spec.worldbody.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[tl.size[0] / 2, tl.size[1] / 2, tl.size[2] / 2],
                            pos=[tl.center[0], tl.center[1], zs - tl.size[2] / 2],
                            contype=ENV_CONTYPE, conaffinity=ENV_CONAFFINITY, group=0,
                            friction=[0.8, 0.01, 0.001], rgba=[0.93, 0.93, 0.9, 1])
    add_board(spec, config, layout, catalog)
    if extras is not None:
        extras(spec)
    if poses is None:
        poses = [([x, y, zs], mj_quat(rotation_from_rpy(0, 0, yaw)).tolist())
                 for x, y, yaw in _stage(chosen, seed, layout)]
    if len(poses) != len(chosen):
        raise TwinError(f"{len(poses)} poses given for {len(chosen)} parts")

    for part, (pos, quat) in zip(chosen, poses, strict=True):
        body = spec.worldbody.add_body(name=body_name(part.name),
                                       pos=[pos[0], pos[1], pos[2] + drop], quat=list(quat))
        body.add_freejoint(name=f"{body_name(part.name)}_free")
        if part.category == "gear":
            _add_gear(body, part, layout)
        else:
            mesh = spec.add_mesh(name=f"{body_name(part.name)}_mesh")
            mesh.uservert = _pin_vertices(part, layout).reshape(-1).tolist()
            body.add_geom(name=f"{body_name(part.name)}_geom", type=mujoco.mjtGeom.mjGEOM_MESH,
                          meshname=mesh.name, density=layout.fit.pin_density,
                          contype=PART_CONTYPE, conaffinity=PART_CONAFFINITY, group=0,
                          condim=4, friction=[1.0, 0.02, 0.002], rgba=[0.75, 0.75, 0.78, 1])

    xarm6.add_xarm6(spec)
    add_grasp_welds(spec, [p.name for p in chosen])
    flange = spec.body("flange")
    T_fc = config.extrinsic.T_flange_camera
    flange.add_site(name="camera_optical", pos=T_fc[:3, 3], quat=mj_quat(T_fc[:3, :3]),
                    size=[0.005, 0, 0], group=ROBOT_SITE_GROUP)
    cam = config.camera
    fy = cam.intrinsics.fy if cam.intrinsics is not None else 384.0 * cam.height / 480.0
    spec.worldbody.add_camera(
        name="d435", mode=mujoco.mjtCamLight.mjCAMLIGHT_FIXED,
        pos=[config.robot.scan_xy[0], config.robot.scan_xy[1], zs + config.robot.camera_height],
        quat=optical_to_camera_quat(np.diag([1.0, -1.0, -1.0])),
        fovy=float(np.degrees(2 * np.arctan(cam.height / 2 / fy))),
    )
    return spec


def build_scene(parts: Sequence[str], seed: int, config: CellConfig | None = None,
                poses: Sequence[PartPose] | None = None,
                fixtures: Callable[[mujoco.MjSpec], None] | None = None,
                extras: Sequence[Callable[[mujoco.MjSpec], None]] = (),
                drop: float = DROP) -> TwinScene:
    """Compile the cell with ``parts`` staged from ``seed`` (or at ``poses``, with ``fixtures``
    such as a platform or tray, see :func:`build_spec`, each ``drop`` above its pose); the arm
    starts at :data:`HOME_Q`. Each of ``extras`` may add to the spec before it is compiled
    (e.g. a calibration target)."""
    config = config or CellConfig()
    spec = build_spec(parts, seed, config, poses, fixtures, drop)
    for extra in extras:
        extra(spec)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise TwinError(f"the twin scene does not compile: {exc}") from exc
    data = mujoco.MjData(model)
    for i, name in enumerate(xarm6.JOINT_NAMES):
        data.qpos[model.joint(name).qposadr[0]] = HOME_Q[i]
        data.ctrl[model.actuator(f"act{i + 1}").id] = HOME_Q[i]
    for side in ("left", "right"):
        data.qpos[model.joint(f"{side}_finger_joint").qposadr[0]] = xarm6.GRIPPER_STROKE / 2
        data.ctrl[model.actuator(f"finger_{side}").id] = xarm6.GRIPPER_STROKE / 2
    mujoco.mj_forward(model, data)
    for _ in range(int(SETTLE_S / model.opt.timestep)):
        mujoco.mj_step(model, data)
    names = tuple(load_catalog().get(n).name for n in parts)
    return TwinScene(model=model, data=data, config=config, parts=names, seed=seed)
