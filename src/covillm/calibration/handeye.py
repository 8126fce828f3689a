"""Eye-in-hand calibration: ``X = T_flange_camera`` from flange poses and board views.

With the board fixed in the base frame, every pose ``i`` sees the same board pose

    T_base_board = T_base_flange_i · X · T_camera_board_i,

so for any pair ``(i, j)``, ``A_ij X = X B_ij`` with ``A_ij = T_base_flange_i⁻¹ T_base_flange_j``
(the flange's motion) and ``B_ij = T_camera_board_i T_camera_board_j⁻¹`` (the camera's).

:func:`calibrate` runs ``cv2.calibrateHandEye`` with all five of OpenCV's methods (Tsai, Park,
Horaud, Andreff, Daniilidis) and scores each ``X`` two ways:

* the AX = XB residual: the mean over all pairs of ``‖t(A X) − t(X B)‖`` (mm) and of the angle
  of ``R(A X)ᵀ R(X B)`` (degrees);
* the reprojection error: the board's base pose is the mean of ``T_base_flange_i X
  T_camera_board_i`` (chordal mean rotation, mean translation); every detected corner ``P_k`` is
  projected through ``T_camera_board_i' = X⁻¹ T_base_flange_i⁻¹ T_base_board`` and the RMS pixel
  distance to where it was detected is reported.

The method with the smallest reprojection error is the start of a joint refinement (``refined``):
``X`` and ``T_base_board`` (12 parameters, rotations as rotation vectors) minimise the
reprojection error of every corner in every view (``scipy.optimize.least_squares``, Huber loss
of 1 px), which is the maximum-likelihood estimate under Gaussian corner noise. The refined
``X`` is kept when it reprojects no worse than its start, else the start is kept.

Bad data is refused before solving (:func:`check_poses`): fewer than :data:`MIN_POSES` poses,
two poses within 1 mm and 0.5° of each other, or rotations below :data:`MIN_ROTATION_DEG` or
about a single axis only.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from covillm.calibration.charuco import BoardView
from covillm.calibration.errors import (
    CalibrationError,
    DuplicatePosesError,
    TooFewPosesError,
    TooLittleRotationError,
)
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import invert, make_T

MIN_POSES = 5
MIN_ROTATION_DEG = 10.0
"""The largest rotation between two poses must reach this; OpenCV's advice is far more (±30°+)."""
DUPLICATE_MM, DUPLICATE_DEG = 1.0, 0.5

METHODS: dict[str, int] = {
    "tsai": cv2.CALIB_HAND_EYE_TSAI,
    "park": cv2.CALIB_HAND_EYE_PARK,
    "horaud": cv2.CALIB_HAND_EYE_HORAUD,
    "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
    "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
}


@dataclass(frozen=True)
class Sample:
    """One calibration pose: where the flange was and how the camera saw the board."""

    T_base_flange: NDArray[np.float64]
    view: BoardView


@dataclass(frozen=True)
class MethodResult:
    """One solver's ``X`` and its scores (``None`` and ``error`` set when the solver failed)."""

    name: str
    T_flange_camera: NDArray[np.float64] | None
    residual_mm: float = float("nan")
    residual_deg: float = float("nan")
    reprojection_px: float = float("nan")
    error: str | None = None


@dataclass
class HandEyeResult:
    """The kept extrinsic, the board's base pose it implies, and every method's scores."""

    T_flange_camera: NDArray[np.float64]
    T_base_board: NDArray[np.float64]
    method: str
    methods: dict[str, MethodResult]
    per_view_px: list[float] = field(default_factory=list)

    @property
    def kept(self) -> MethodResult:
        return self.methods[self.method]


def angle_deg(R: NDArray[np.float64]) -> float:
    """Rotation angle of ``R`` in degrees."""
    c = (np.trace(R) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def pose_error(T_est: NDArray[np.float64], T_true: NDArray[np.float64]) -> tuple[float, float]:
    """Translation (mm) and rotation (degrees) between two poses of the same frame."""
    dt = float(np.linalg.norm(T_est[:3, 3] - T_true[:3, 3])) * 1000.0
    return dt, angle_deg(T_est[:3, :3].T @ T_true[:3, :3])


def check_poses(poses: Sequence[NDArray[np.float64]]) -> None:
    """Refuse pose sets that cannot determine ``X`` (see the module docstring)."""
    n = len(poses)
    if n < MIN_POSES:
        raise TooFewPosesError(
            f"hand-eye calibration needs at least {MIN_POSES} poses with the board in view, "
            f"got {n}"
        )
    axes = []
    largest = 0.0
    duplicate: str | None = None
    for (i, Ti), (j, Tj) in itertools.combinations(enumerate(poses), 2):
        dt, dr = pose_error(Ti, Tj)
        if duplicate is None and dt < DUPLICATE_MM and dr < DUPLICATE_DEG:
            duplicate = (f"poses {i + 1} and {j + 1} are the same ({dt:.2f} mm, {dr:.2f}° apart): "
                         "move the arm between captures")
        rv = Rotation.from_matrix(Ti[:3, :3].T @ Tj[:3, :3]).as_rotvec()
        largest = max(largest, float(np.degrees(np.linalg.norm(rv))))
        axes.append(rv)
    if largest < MIN_ROTATION_DEG:
        raise TooLittleRotationError(
            f"the poses rotate at most {largest:.1f}° from each other (needs {MIN_ROTATION_DEG:.0f}"
            "°; tilt the flange by about ±30° about each axis)"
        )
    if duplicate is not None:
        raise DuplicatePosesError(duplicate)
    s = np.linalg.svd(np.asarray(axes), compute_uv=False)
    if s[1] < 0.05 * s[0]:
        raise TooLittleRotationError(
            "every pose rotates about the same axis: tilt the flange about a second axis too"
        )


def _base_board(
    X: NDArray[np.float64], samples: Sequence[Sample]
) -> NDArray[np.float64]:
    """The board's base pose implied by ``X``: mean of ``T_base_flange_i X T_camera_board_i``."""
    Ts = [s.T_base_flange @ X @ s.view.T_camera_board for s in samples]
    R = Rotation.from_matrix(np.array([T[:3, :3] for T in Ts])).mean().as_matrix()
    return make_T(R, np.mean([T[:3, 3] for T in Ts], axis=0))


def _residuals_px(
    X: NDArray[np.float64],
    T_base_board: NDArray[np.float64],
    samples: Sequence[Sample],
    intrinsics: Intrinsics,
) -> list[NDArray[np.float64]]:
    """Per view, the (N, 2) pixel errors of its corners under ``X`` and ``T_base_board``."""
    from covillm.calibration.charuco import project

    X_inv = invert(X)
    out = []
    for s in samples:
        T_cb = X_inv @ invert(s.T_base_flange) @ T_base_board
        out.append(project(intrinsics, T_cb, s.view.object_points) - s.view.image_points)
    return out


def _rms(errors: list[NDArray[np.float64]]) -> float:
    e = np.concatenate(errors)
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


def axxb_residual(X: NDArray[np.float64], samples: Sequence[Sample]) -> tuple[float, float]:
    """Mean ``‖t(AX) − t(XB)‖`` (mm) and rotation angle (degrees) over all pose pairs."""
    dts, drs = [], []
    for si, sj in itertools.combinations(samples, 2):
        A = invert(si.T_base_flange) @ sj.T_base_flange
        B = si.view.T_camera_board @ invert(sj.view.T_camera_board)
        dt, dr = pose_error(A @ X, X @ B)
        dts.append(dt)
        drs.append(dr)
    return float(np.mean(dts)), float(np.mean(drs))


def _score(name: str, X: NDArray[np.float64], samples: Sequence[Sample],
           intrinsics: Intrinsics, T_base_board: NDArray[np.float64] | None = None
           ) -> MethodResult:
    res_mm, res_deg = axxb_residual(X, samples)
    T_bb = _base_board(X, samples) if T_base_board is None else T_base_board
    reproj = _rms(_residuals_px(X, T_bb, samples, intrinsics))
    return MethodResult(name, X, res_mm, res_deg, reproj)


def _pack(X: NDArray[np.float64], T_bb: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.concatenate([Rotation.from_matrix(X[:3, :3]).as_rotvec(), X[:3, 3],
                           Rotation.from_matrix(T_bb[:3, :3]).as_rotvec(), T_bb[:3, 3]])


def _unpack(p: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    X = make_T(Rotation.from_rotvec(p[0:3]).as_matrix(), p[3:6])
    return X, make_T(Rotation.from_rotvec(p[6:9]).as_matrix(), p[9:12])


def refine(
    X0: NDArray[np.float64], samples: Sequence[Sample], intrinsics: Intrinsics
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Joint least-squares refinement of ``X`` and ``T_base_board`` on the reprojection error."""

    def fun(p: NDArray[np.float64]) -> NDArray[np.float64]:
        X, T_bb = _unpack(p)
        return np.concatenate([e.reshape(-1) for e in _residuals_px(X, T_bb, samples, intrinsics)])

    sol = least_squares(fun, _pack(X0, _base_board(X0, samples)), loss="huber", f_scale=1.0,
                        x_scale="jac")
    return _unpack(sol.x)


def calibrate(samples: Sequence[Sample], intrinsics: Intrinsics,
              refine_joint: bool = True) -> HandEyeResult:
    """All five OpenCV methods, scored, then the joint refinement of the best (see above)."""
    check_poses([s.T_base_flange for s in samples])
    R_g2b = [s.T_base_flange[:3, :3] for s in samples]
    t_g2b = [s.T_base_flange[:3, 3].reshape(3, 1) for s in samples]
    R_t2c = [s.view.T_camera_board[:3, :3] for s in samples]
    t_t2c = [s.view.T_camera_board[:3, 3].reshape(3, 1) for s in samples]
    methods: dict[str, MethodResult] = {}
    for name, flag in METHODS.items():
        try:
            R, t = cv2.calibrateHandEye(R_g2b, t_g2b, R_t2c, t_t2c, method=flag)
        except cv2.error as exc:
            methods[name] = MethodResult(name, None, error=str(exc).strip().splitlines()[-1])
            continue
        X = make_T(np.asarray(R), np.asarray(t).reshape(3))
        if not np.all(np.isfinite(X)):
            methods[name] = MethodResult(name, None, error="non-finite result")
            continue
        methods[name] = _score(name, X, samples, intrinsics)
    solved = [m for m in methods.values() if m.T_flange_camera is not None]
    if not solved:
        raise CalibrationError("every hand-eye method failed on these poses: " + "; ".join(
            f"{m.name}: {m.error}" for m in methods.values()))
    best = min(solved, key=lambda m: m.reprojection_px)
    assert best.T_flange_camera is not None
    kept_name, X_kept = best.name, best.T_flange_camera
    T_bb = _base_board(X_kept, samples)
    if refine_joint:
        X_ref, T_ref = refine(best.T_flange_camera, samples, intrinsics)
        refined = _score("refined", X_ref, samples, intrinsics, T_ref)
        methods["refined"] = refined
        if refined.reprojection_px <= best.reprojection_px:
            kept_name, X_kept, T_bb = "refined", X_ref, T_ref
    per_view = [float(np.sqrt(np.mean(np.sum(e**2, axis=1))))
                for e in _residuals_px(X_kept, T_bb, samples, intrinsics)]
    return HandEyeResult(X_kept, T_bb, kept_name, methods, per_view)
