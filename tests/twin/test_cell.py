"""The twin cell: arm and camera behind the hardware interfaces, and its ground truth."""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np
import pytest

from covillm.camera.base import Camera
from covillm.catalog import load_catalog
from covillm.config import CellConfig, parse_config
from covillm.geometry.intrinsics import Intrinsics
from covillm.robot.base import Robot
from covillm.robot.skills import go_to_scan_pose
from covillm.twin.cell import TwinCell, camera_intrinsics
from covillm.twin.scene import load_cell_layout

PARTS = ("big gear", "small circular pin", "medium rectangular pin")


@pytest.fixture(scope="module")
def cell() -> Iterator[TwinCell]:
    c = TwinCell(parts=PARTS, seed=3)
    c.robot.connect()
    go_to_scan_pose(c.robot, c.config)
    yield c
    c.close()


def test_exposes_the_hardware_interfaces(cell: TwinCell) -> None:
    assert isinstance(cell.robot, Robot)
    assert isinstance(cell.camera, Camera)
    assert cell.parts == PARTS


def test_ground_truth_is_the_top_face_centre(cell: TwinCell) -> None:
    catalog = load_catalog()
    staging = load_cell_layout().staging
    truth = cell.ground_truth()
    assert [t.name for t in truth] == list(PARTS)
    for t in truth:
        x, y, z = t.top_center
        assert z == pytest.approx(catalog.get(t.name).standing_height, abs=1e-3)
        assert abs(x - staging.center[0]) <= staging.size[0] / 2
        assert abs(y - staging.center[1]) <= staging.size[1] / 2
        # the part body's origin is its bottom centre, straight below the top centre
        T = cell.scene.part_pose(t.name)
        assert np.allclose(T[:2, 3], (x, y), atol=1e-3)


def test_camera_rides_on_the_flange(cell: TwinCell) -> None:
    T_expected = cell.robot.flange_pose() @ cell.config.extrinsic.T_flange_camera
    T_camera = cell.camera.T_world_camera()
    assert np.allclose(T_camera, T_expected, atol=1e-6)
    # at the scan pose the optical axis points straight down from camera_height
    r = cell.config.robot
    assert T_camera[2, 3] == pytest.approx(r.surface_z + r.camera_height, abs=5e-4)
    assert np.allclose(T_camera[:3, 2], [0, 0, -1], atol=1e-3)


def test_frames_show_the_surface_at_camera_height(cell: TwinCell) -> None:
    with cell.camera:
        frame = cell.camera.read()
    raw = np.asanyarray(frame.get_data())
    valid = raw[raw > 0]
    assert np.median(valid) == pytest.approx(cell.config.robot.camera_height * 1000, abs=2)
    # the parts stand above the table: depth readings nearer than the surface exist
    assert np.sum(valid < 390) > 300


def test_truth_follows_a_moved_part() -> None:
    with TwinCell(parts=("small gear",), seed=0) as c:
        before = np.array(c.ground_truth()[0].top_center)
        b = c.scene.part_body("small gear")
        adr = c.scene.model.jnt_qposadr[c.scene.model.body_jntadr[b]]
        c.scene.data.qpos[adr : adr + 2] += (0.01, -0.02)
        mujoco.mj_forward(c.scene.model, c.scene.data)
        after = np.array(c.ground_truth()[0].top_center)
    assert np.allclose(after - before, (0.01, -0.02, 0.0), atol=1e-6)


def test_camera_intrinsics_from_the_config() -> None:
    assert camera_intrinsics(CellConfig()).fx == pytest.approx(384.0)
    custom = Intrinsics(width=640, height=480, fx=390.0, fy=391.0, ppx=321.0, ppy=239.0)
    config = parse_config({"camera": {"intrinsics": custom.model_dump()}})
    assert camera_intrinsics(config) == custom
    small = camera_intrinsics(parse_config({"camera": {"width": 320, "height": 240}}))
    assert (small.width, small.fx) == (320, pytest.approx(192.0))
