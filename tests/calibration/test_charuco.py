"""ChArUco: a board warped into an image by a known homography comes out at its pose."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from covillm.calibration.charuco import (
    BOARD_MARKER,
    CALIBRATION_TARGET,
    board_image,
    detect,
    write_target,
)
from covillm.calibration.errors import BoardNotSeenError
from covillm.calibration.handeye import pose_error
from covillm.calibration.poses import look_at
from covillm.errors import InputError
from covillm.geometry.transforms import invert
from tests.calibration.synth_views import K

PX_PER_M = 4000.0


def _render(T_camera_board: np.ndarray) -> np.ndarray:
    """The board image mapped through H = K [r1 r2 t] · S⁻¹ (S: board metres → texture px)."""
    tex = board_image(CALIBRATION_TARGET, PX_PER_M)
    S = np.diag([PX_PER_M, PX_PER_M, 1.0])
    # A texture pixel centre (i, j) sits at ((i + 0.5) / s, (j + 0.5) / s) on the board.
    S[:2, 2] = -0.5
    H = K.K @ T_camera_board[:3, [0, 1, 3]] @ np.linalg.inv(S)
    img = cv2.warpPerspective(tex, H, (K.width, K.height), flags=cv2.INTER_AREA,
                              borderValue=255)
    return np.asarray(img, dtype=np.uint8)


@pytest.mark.parametrize("tilt", [0.0, 25.0])
def test_detected_pose_matches_the_warp(tilt: float) -> None:
    c = CALIBRATION_TARGET.center
    t = np.radians(tilt)
    eye = c + 0.35 * np.array([np.sin(t), 0.0, -np.cos(t)])
    T_board_camera = look_at(c, eye, np.array([1.0, 0.0, 0.0]), np.radians(10))
    T_cb = invert(T_board_camera)
    view = detect(_render(T_cb), K)
    assert len(view.ids) == (CALIBRATION_TARGET.squares_x - 1) * (CALIBRATION_TARGET.squares_y - 1)
    mm, deg = pose_error(view.T_camera_board, T_cb)
    assert mm < 0.5 and deg < 0.1
    assert view.reprojection_px < 0.3


def test_nothing_in_view_is_one_clear_error() -> None:
    with pytest.raises(BoardNotSeenError, match="not seen: 0 corners"):
        detect(np.full((K.height, K.width), 200, np.uint8), K)


def test_the_board_marker_is_not_the_target() -> None:
    T_cb = invert(look_at(CALIBRATION_TARGET.center, CALIBRATION_TARGET.center +
                          np.array([0, 0, -0.35]), np.array([1.0, 0, 0]), 0.0))
    with pytest.raises(BoardNotSeenError):
        detect(_render(T_cb), K, BOARD_MARKER)


def test_target_prints_at_true_scale(tmp_path: Path) -> None:
    png = write_target(tmp_path / "t.png", dpi=300)
    with Image.open(png) as im:
        w_in = im.size[0] / im.info["dpi"][0]
    assert w_in * 25.4 == pytest.approx(270 + 20, abs=0.2)
    pdf = write_target(tmp_path / "t.pdf", dpi=300)
    assert pdf.read_bytes()[:4] == b"%PDF"
    with pytest.raises(InputError, match=r"\.pdf or \.png"):
        write_target(tmp_path / "t.jpg")
