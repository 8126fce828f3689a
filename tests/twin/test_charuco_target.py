"""The twin's ChArUco target and colour camera: a rendered board comes out at its true pose."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.calibration.board_pose import T_plate_marker
from covillm.calibration.charuco import BOARD_MARKER, CALIBRATION_TARGET, detect
from covillm.calibration.handeye import angle_deg, pose_error
from covillm.config import CellConfig
from covillm.geometry.transforms import invert
from covillm.robot.skills import go_to_scan_pose
from covillm.studies.calibration_twin import twin_cell
from covillm.twin.charuco_target import MARKER_STICKER_M, mount_offset
from covillm.twin.colour import T_DEPTH_COLOUR


@pytest.mark.parametrize("seed", range(20))
def test_mount_offset_is_bounded_and_not_small(seed: int) -> None:
    T = mount_offset(seed)
    mm = np.linalg.norm(T[:3, 3]) * 1000
    deg = angle_deg(T[:3, :3])
    assert 2.0 <= mm <= 5.0 and 1.0 <= deg <= 2.0


def test_target_and_marker_are_seen_where_they_are() -> None:
    cfg = CellConfig()
    with twin_cell(4, cfg) as twin:
        twin.robot.connect()
        go_to_scan_pose(twin.robot, cfg)
        frame = twin.camera.read_colour()
        assert frame.image.shape == (720, 1280, 3)
        view = detect(frame.image, frame.intrinsics, CALIBRATION_TARGET)
        T_base_colour = twin.robot.flange_pose() @ twin.T_flange_camera_truth @ T_DEPTH_COLOUR
        assert twin.T_base_target is not None
        mm, deg = pose_error(T_base_colour @ view.T_camera_board, twin.T_base_target)
        assert mm < 1.0 and deg < 0.2
        # With the nominal extrinsic the same view lands elsewhere (the mount is off).
        T_nominal = twin.robot.flange_pose() @ twin.T_flange_camera_nominal @ T_DEPTH_COLOUR
        assert pose_error(T_nominal @ view.T_camera_board, twin.T_base_target)[0] > 2.0
        # The board marker, looked at from above it.
        T_marker = twin.T_base_plate @ T_plate_marker(cfg)
        c = (T_marker @ np.append(BOARD_MARKER.center, 1.0))[:3]
        T_bc = np.array(twin.T_base_plate)
        T_bc[:3, :3] = np.diag([1.0, -1.0, -1.0])
        T_bc[:3, 3] = c + np.array([0.0, 0.0, 0.3])
        twin.robot.move_to(T_bc @ invert(twin.T_flange_camera_truth))
        frame = twin.camera.read_colour()
        mview = detect(frame.image, frame.intrinsics, BOARD_MARKER)
        T_base_colour = twin.robot.flange_pose() @ twin.T_flange_camera_truth @ T_DEPTH_COLOUR
        T_seen = T_base_colour @ mview.T_camera_board
        mm, deg = pose_error(T_seen, T_marker)
        assert abs(T_seen[2, 3] - T_marker[2, 3] - MARKER_STICKER_M) < 1e-3
        assert mm < 1.0 and deg < 0.3
