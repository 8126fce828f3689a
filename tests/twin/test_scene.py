"""The twin cell: board geometry, staging, determinism, the camera mount."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest

from covillm.catalog import load_catalog
from covillm.config import CellConfig
from covillm.geometry.transforms import invert, transform_point
from covillm.robot.skills import scan_pose
from covillm.twin import xarm6
from covillm.twin.scene import (
    TwinError,
    TwinScene,
    build_scene,
    load_cell_layout,
    optical_to_camera_quat,
)

ALL = tuple(load_catalog().names())
FX = FY = 384.0
PPX, PPY, W, H = 320.0, 240.0, 640, 480


@pytest.fixture(scope="module")
def scene() -> TwinScene:
    return build_scene(ALL, seed=0)


def _project(T_base_camera: np.ndarray, p_base: np.ndarray) -> np.ndarray:
    p = transform_point(invert(T_base_camera), p_base)
    return np.column_stack([FX * p[:, 0] / p[:, 2] + PPX, FY * p[:, 1] / p[:, 2] + PPY])


def _ray_down(scene: TwinScene, x: float, y: float, z0: float = 0.3) -> float:
    """z of the first cell geom (group 0) below (x, y, z0)."""
    geomid = np.zeros(1, dtype=np.int32)
    groups = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)
    dist = mujoco.mj_ray(scene.model, scene.data, np.array([x, y, z0]), np.array([0, 0, -1.0]),
                         groups, 1, -1, geomid)
    assert dist >= 0
    return z0 - dist


def test_bodies_named_after_the_catalog(scene: TwinScene) -> None:
    assert scene.parts == ALL
    for name in ALL:
        body = scene.model.body(name.replace(" ", "_"))
        assert scene.part_body(name) == body.id
        assert scene.model.jnt_type[body.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
    assert scene.part_body("20-tooth gear") == scene.part_body("small gear")
    with pytest.raises(TwinError, match="not in this scene"):
        scene.part_body("flux capacitor")
    with pytest.raises(TwinError, match="unknown slot"):
        scene.slot_pose("round_99")


def test_same_seed_same_scene_other_seed_other_scene() -> None:
    a = build_scene(["big gear", "small circular pin"], seed=4)
    b = build_scene(["big gear", "small circular pin"], seed=4)
    c = build_scene(["big gear", "small circular pin"], seed=5)
    for name in a.parts:
        np.testing.assert_array_equal(a.part_pose(name), b.part_pose(name))
    assert not np.allclose(a.part_pose("big gear"), c.part_pose("big gear"))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_parts_rest_apart_upright_and_in_the_scan_view(seed: int) -> None:
    scene = build_scene(ALL, seed=seed)
    catalog = load_catalog()
    spacing = load_cell_layout().staging.spacing
    poses = {n: scene.part_pose(n) for n in ALL}
    for a, b in itertools.combinations(ALL, 2):
        # bounding circles: round parts their radius, rectangular pins their half-diagonal
        ra, rb = (np.hypot(*catalog.get(n).footprint) / 2 if "rect" in n
                  else catalog.get(n).footprint[0] / 2 for n in (a, b))
        gap = np.linalg.norm(poses[a][:2, 3] - poses[b][:2, 3]) - ra - rb
        assert gap > spacing - 1e-3, (a, b)
    # resting on the surface, upright, no part touching another
    for name, T in poses.items():
        assert abs(T[2, 3] - scene.config.robot.surface_z) < 5e-4, name
        assert T[2, 2] > np.cos(np.radians(1.0)), name
    part_bodies = {scene.part_body(n) for n in ALL}
    for c in scene.data.contact[: scene.data.ncon]:
        b1, b2 = (scene.model.geom_bodyid[g] for g in (c.geom1, c.geom2))
        assert not (b1 in part_bodies and b2 in part_bodies)
    # every footprint projects inside the 640x480 depth image from the scan pose, 20 px margin
    T_bc = scan_pose(scene.config) @ scene.config.extrinsic.T_flange_camera
    for name, T in poses.items():
        fx, fy = catalog.get(name).footprint
        corners = np.array([[sx * fx / 2, sy * fy / 2, 0.0] for sx in (-1, 1) for sy in (-1, 1)])
        uv = _project(T_bc, transform_point(T, corners))
        assert np.all(uv >= 20) and np.all(uv[:, 0] <= W - 20) and np.all(uv[:, 1] <= H - 20)


def test_board_is_outside_the_scan_view(scene: TwinScene) -> None:
    w, h, _ = load_catalog().board.size
    corners = np.array([[x, y, 0.0] for x in (0, w) for y in (0, h)])
    T_bc = scan_pose(scene.config) @ scene.config.extrinsic.T_flange_camera
    uv = _project(T_bc, transform_point(scene.T_base_plate, corners))
    outside = (np.all(uv[:, 0] < 0) or np.all(uv[:, 0] > W) or np.all(uv[:, 1] < 0)
               or np.all(uv[:, 1] > H))
    assert outside


def test_holes_are_cavities_to_the_hole_depth(scene: TwinScene) -> None:
    catalog = load_catalog()
    top = scene.T_base_plate[2, 3]
    for slot in catalog.slots:
        T = scene.slot_pose(slot.name)
        x, y = T[0, 3], T[1, 3]
        if slot.kind == "shaft":
            gear_plate = load_cell_layout().board.gear_plate[2]
            assert abs(T[2, 3] - (top + gear_plate)) < 1e-9
            shaft_top = _ray_down(scene, x, y)
            assert abs(shaft_top - (T[2, 3] + load_cell_layout().board.shaft_height)) < 1e-4
            continue
        assert abs(T[2, 3] - top) < 1e-9
        assert abs(_ray_down(scene, x, y) - (top - catalog.board.hole_depth)) < 1e-6
        half = (slot.diameter or slot.section[0]) / 2  # type: ignore[index]
        # just inside the wall the cavity is open, just outside it is plate
        assert _ray_down(scene, x + half - 3e-4, y) < top - 0.02
        assert abs(_ray_down(scene, x + half + 1e-3, y) - top) < 1e-6
    # beside the board: the table
    assert abs(_ray_down(scene, 0.45, 0.0) - scene.config.robot.surface_z) < 1e-6


def test_camera_mount_and_world_camera(scene: TwinScene) -> None:
    m, d = scene.model, scene.data
    cam = m.camera("d435")
    assert cam.mode[0] == mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    assert m.cam_bodyid[cam.id] == 0
    site = d.site("camera_optical")
    T_bf = np.eye(4)
    T_bf[:3, :3] = d.xmat[m.body("flange").id].reshape(3, 3)
    T_bf[:3, 3] = d.xpos[m.body("flange").id]
    T_bc = T_bf @ scene.config.extrinsic.T_flange_camera
    np.testing.assert_allclose(site.xpos, T_bc[:3, 3], atol=1e-9)
    np.testing.assert_allclose(site.xmat.reshape(3, 3), T_bc[:3, :3], atol=1e-9)


def test_optical_frame_to_mujoco_camera() -> None:
    q = optical_to_camera_quat(np.diag([1.0, -1.0, -1.0]))  # optical z pointing down
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    # the MuJoCo camera looks along its −z: straight down here
    np.testing.assert_allclose(-R.reshape(3, 3)[:, 2], [0, 0, -1], atol=1e-12)


def test_surface_height_follows_the_config() -> None:
    config = CellConfig()
    config.robot.surface_z = 0.02
    scene = build_scene(["medium gear"], seed=1, config=config)
    assert abs(scene.part_pose("medium gear")[2, 3] - 0.02) < 5e-4
    assert abs(scene.T_base_plate[2, 3] - (0.02 + 0.016 + 0.009)) < 1e-12


def test_bad_part_lists_are_refused() -> None:
    with pytest.raises(TwinError, match="unknown part"):
        build_scene(["flux capacitor"], seed=0)
    with pytest.raises(TwinError, match="twice"):
        build_scene(["big gear", "large gear"], seed=0)


def test_scene_fk_is_the_dh_chain(scene: TwinScene) -> None:
    d = mujoco.MjData(scene.model)
    adr = [scene.model.joint(n).qposadr[0] for n in xarm6.JOINT_NAMES]
    q = np.array([0.3, -0.2, -0.9, 0.5, 1.0, -0.7])
    d.qpos[adr] = q
    mujoco.mj_kinematics(scene.model, d)
    np.testing.assert_allclose(d.xpos[scene.model.body("flange").id],
                               xarm6.dh_forward_kinematics(q)[:3, 3], atol=1e-9)
