"""ChArUco boards through OpenCV's current API: definition, printable target, detection, pose.

Board frame (OpenCV's): origin at the board's top-left outer corner as printed, +x along the
squares' rows to the right, +y down the printed sheet, +z into the sheet. Chessboard corner
``k`` lies at ``((k mod (nx−1)) + 1, (k div (nx−1)) + 1) · s`` for squares of side ``s``.

Detection is ``cv2.aruco.CharucoDetector(board).detectBoard(image)`` (ChArUco corners refined to
sub-pixel between the markers found); the pose is ``board.matchImagePoints`` followed by
``cv2.solvePnP`` (iterative Levenberg–Marquardt on the reprojection error, after an initial
planar homography), giving ``T_camera_board``. The reprojection error reported is the RMS, in
pixels, of ``‖π(K, T_camera_board · P_k) − p_k‖`` over the corners used.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.calibration.errors import BoardNotSeenError, CalibrationError
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import make_T

MIN_CORNERS = 6
"""Fewest ChArUco corners a pose is computed from (PnP on a plane needs 4; 6 for margin)."""


@dataclass(frozen=True)
class CharucoSpec:
    """A ChArUco board: squares along x and y, square and marker sides (m), dictionary, ids."""

    squares_x: int = 9
    squares_y: int = 6
    square_m: float = 0.030
    marker_m: float = 0.022
    dictionary: str = "DICT_5X5_100"
    first_id: int = 0

    def __post_init__(self) -> None:
        if self.squares_x < 3 or self.squares_y < 3:
            raise CalibrationError("a ChArUco board needs at least 3 x 3 squares")
        if not 0 < self.marker_m < self.square_m:
            raise CalibrationError("the marker must be smaller than its square")
        if not hasattr(cv2.aruco, self.dictionary):
            raise CalibrationError(f"unknown ArUco dictionary {self.dictionary!r}")

    @property
    def size_m(self) -> tuple[float, float]:
        """Printed width and height of the squares area (m)."""
        return self.squares_x * self.square_m, self.squares_y * self.square_m

    @property
    def n_markers(self) -> int:
        return (self.squares_x * self.squares_y) // 2

    @property
    def center(self) -> NDArray[np.float64]:
        """The board's centre in the board frame (m)."""
        w, h = self.size_m
        return np.array([w / 2, h / 2, 0.0])

    def board(self) -> cv2.aruco.CharucoBoard:
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        ids = np.arange(self.first_id, self.first_id + self.n_markers, dtype=np.int32)
        return cv2.aruco.CharucoBoard(
            (self.squares_x, self.squares_y), self.square_m, self.marker_m, dictionary, ids
        )

    def corner_points(self) -> NDArray[np.float64]:
        """All chessboard corners in the board frame, (N, 3) m, index = ChArUco corner id."""
        return np.asarray(self.board().getChessboardCorners(), dtype=np.float64).reshape(-1, 3)


CALIBRATION_TARGET = CharucoSpec()
"""The hand-eye target: 9 x 6 squares of 30 mm (270 x 180 mm, prints on A4 landscape)."""

BOARD_MARKER = CharucoSpec(4, 4, 0.024, 0.018, "DICT_5X5_100", first_id=50)
"""The task-board marker: 4 x 4 squares of 24 mm, ids 50–57, fixed on the plate (see
:mod:`covillm.calibration.board_pose`)."""


def board_image(spec: CharucoSpec, px_per_m: float, margin_m: float = 0.0) -> NDArray[np.uint8]:
    """The board as a grey image at ``px_per_m`` with a white margin (rows = board y)."""
    w, h = spec.size_m
    W, H = round((w + 2 * margin_m) * px_per_m), round((h + 2 * margin_m) * px_per_m)
    img = spec.board().generateImage((W, H), marginSize=round(margin_m * px_per_m), borderBits=1)
    return np.asarray(img, dtype=np.uint8)


def write_target(path: str | Path, spec: CharucoSpec = CALIBRATION_TARGET, dpi: int = 600) -> Path:
    """Write the target to print at true scale: PDF or PNG with ``dpi`` in its header.

    A 10 mm white margin surrounds the squares (the detector needs a quiet zone). Print at
    100 % ("actual size"), then measure one square: it must be ``square_m``.
    """
    path = Path(path)
    if path.suffix.lower() not in (".pdf", ".png"):
        raise InputError(f"target file must end in .pdf or .png, got {path.name}")
    from PIL import Image

    px_per_m = dpi / 0.0254
    img = Image.fromarray(board_image(spec, px_per_m, margin_m=0.010))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        img.save(path, resolution=float(dpi)) if path.suffix.lower() == ".pdf" else img.save(
            path, dpi=(dpi, dpi)
        )
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc}") from exc
    return path


@dataclass(frozen=True)
class BoardView:
    """A board seen in one image: its pose in the camera frame and the corners it came from."""

    T_camera_board: NDArray[np.float64]
    ids: NDArray[np.int32]
    image_points: NDArray[np.float64]
    object_points: NDArray[np.float64]
    reprojection_px: float


def _gray(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    if image.ndim == 3:
        return np.asarray(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY), dtype=np.uint8)
    return image


def project(
    intrinsics: Intrinsics, T_camera_board: NDArray[np.float64], points: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Pixels of board-frame points seen from ``T_camera_board``."""
    R, t = T_camera_board[:3, :3], T_camera_board[:3, 3]
    rvec, _ = cv2.Rodrigues(R)
    uv, _ = cv2.projectPoints(
        np.asarray(points, dtype=np.float64).reshape(-1, 3), rvec, t, intrinsics.K,
        np.asarray(intrinsics.coeffs),
    )
    return np.asarray(uv, dtype=np.float64).reshape(-1, 2)


def detect(
    image: NDArray[np.uint8], intrinsics: Intrinsics, spec: CharucoSpec = CALIBRATION_TARGET
) -> BoardView:
    """Find the board and its pose; :class:`BoardNotSeenError` if fewer than
    :data:`MIN_CORNERS` corners are found."""
    board = spec.board()
    detector = cv2.aruco.CharucoDetector(board)
    corners, ids, _, _ = detector.detectBoard(_gray(image))
    n = 0 if ids is None else len(ids)
    if n < MIN_CORNERS:
        raise BoardNotSeenError(
            f"ChArUco board ({spec.squares_x}x{spec.squares_y}, {spec.dictionary}, ids from "
            f"{spec.first_id}) not seen: {n} corners found, {MIN_CORNERS} needed"
        )
    obj, img = board.matchImagePoints(corners, ids)  # type: ignore[call-overload]
    obj = np.asarray(obj, dtype=np.float64).reshape(-1, 3)
    img = np.asarray(img, dtype=np.float64).reshape(-1, 2)
    K, dist = intrinsics.K, np.asarray(intrinsics.coeffs)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_IPPE)
    if ok:
        ok, rvec, tvec = cv2.solvePnP(
            obj, img, K, dist, rvec, tvec, useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE
        )
    if not ok:
        raise BoardNotSeenError("ChArUco corners found but no pose fits them")
    R, _ = cv2.Rodrigues(rvec)
    T = make_T(R, tvec.reshape(3))
    err = img - project(intrinsics, T, obj)
    rms = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    return BoardView(
        T_camera_board=T,
        ids=np.asarray(ids, dtype=np.int32).reshape(-1),
        image_points=img,
        object_points=obj,
        reprojection_px=rms,
    )
