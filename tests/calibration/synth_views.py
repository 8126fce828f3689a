"""Synthetic board views for the calibration tests: corners projected from a known geometry."""

from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from covillm.calibration.charuco import CALIBRATION_TARGET, BoardView, project
from covillm.calibration.handeye import Sample
from covillm.calibration.poses import look_at
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import invert, make_T

K = Intrinsics(width=1280, height=720, fx=920.0, fy=920.0, ppx=640.0, ppy=360.0)
X_TRUE = make_T(Rotation.from_euler("xyz", [1.2, -0.8, 91.0], degrees=True).as_matrix(),
                [0.074, 0.003, 0.031])
T_BASE_BOARD = make_T(np.diag([1.0, -1.0, -1.0]), [0.25, 0.29, 0.001])


def view_from(T_camera_board: np.ndarray, rng: np.random.Generator,
              noise_px: float = 0.2) -> BoardView:
    obj = CALIBRATION_TARGET.corner_points()
    img = project(K, T_camera_board, obj) + rng.normal(0.0, noise_px, (len(obj), 2))
    ok, rvec, tvec = cv2.solvePnP(obj, img, K.K, np.zeros(5), flags=cv2.SOLVEPNP_IPPE)
    assert ok
    R, _ = cv2.Rodrigues(rvec)
    return BoardView(make_T(R, tvec.reshape(3)), np.arange(len(obj), dtype=np.int32), img, obj,
                     0.0)


def camera_poses(n: int, seed: int = 0, tilt_deg: float = 25.0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    c = (T_BASE_BOARD @ np.append(CALIBRATION_TARGET.center, 1.0))[:3]
    out = []
    for k in range(n):
        th = np.radians(tilt_deg) * rng.uniform(0.3, 1.0)
        ph = rng.uniform(0, 2 * np.pi)
        u = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
        out.append(look_at(c, c + 0.35 * u, np.array([0.0, -1.0, 0.0]),
                           np.radians(rng.uniform(-30, 30)) if k else 0.0))
    return out


def samples(n: int, seed: int = 0, noise_px: float = 0.2) -> list[Sample]:
    rng = np.random.default_rng(seed + 100)
    out = []
    for T_base_camera in camera_poses(n, seed):
        T_bf = T_base_camera @ invert(X_TRUE)
        T_cb = invert(T_base_camera) @ T_BASE_BOARD
        out.append(Sample(T_bf, view_from(T_cb, rng, noise_px)))
    return out
