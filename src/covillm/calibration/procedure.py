"""The hand-eye and board procedures on a cell, through the Camera and Robot interfaces only.

Automatic hand-eye (:func:`hand_eye_auto`): go to the scan pose and find the target (a board
not in view stops here); take the board's approximate pose from that view with the nominal
extrinsic; plan poses around it (:mod:`.poses`); at each pose move, read colour, detect the
board, record ``T_base_flange`` as the arm reports it; then :func:`~.handeye.calibrate`.
Manual capture (:func:`hand_eye_manual`): the operator moves the arm in free-drive and presses
Enter at each pose.

The colour camera is what sees the board, so the solve gives ``T_flange_colour``; the depth
camera's extrinsic, which the localization needs, is ``T_flange_camera = T_flange_colour ·
T_depth_colour⁻¹`` with ``T_depth_colour`` from the camera (librealsense's extrinsics on the
device).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from covillm.calibration.charuco import CALIBRATION_TARGET, BoardView, CharucoSpec, detect
from covillm.calibration.errors import BoardNotSeenError, CalibrationError
from covillm.calibration.handeye import HandEyeResult, MethodResult, Sample, calibrate
from covillm.calibration.poses import plan_poses
from covillm.camera.base import Camera, ColourFrame
from covillm.config import CellConfig
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import invert, make_T
from covillm.robot import skills
from covillm.robot.base import Robot, WorkspaceError

Progress = Callable[[str], None]


@dataclass
class HandEyeRun:
    """What a hand-eye run saw and solved. Extrinsics are of the depth camera."""

    result: HandEyeResult
    samples: list[Sample]
    colour_intrinsics: Intrinsics
    T_depth_colour: NDArray[np.float64]
    skipped: list[str] = field(default_factory=list)

    def depth_extrinsic(self, T_flange_colour: NDArray[np.float64]) -> NDArray[np.float64]:
        return T_flange_colour @ invert(self.T_depth_colour)

    @property
    def T_flange_camera(self) -> NDArray[np.float64]:
        return self.depth_extrinsic(self.result.T_flange_camera)

    def method_extrinsic(self, m: MethodResult) -> NDArray[np.float64] | None:
        return None if m.T_flange_camera is None else self.depth_extrinsic(m.T_flange_camera)


def read_colour(camera: Camera) -> ColourFrame:
    frame = camera.read_colour()
    if frame is None:
        raise CalibrationError(
            "the camera delivers no colour stream; calibration needs colour (camera.colour = true)"
        )
    return frame


def view_board(camera: Camera, spec: CharucoSpec) -> tuple[ColourFrame, BoardView]:
    frame = read_colour(camera)
    return frame, detect(frame.image, frame.intrinsics, spec)


def _reachable(robot: Robot) -> Callable[[NDArray[np.float64]], bool]:
    def ok(T: NDArray[np.float64]) -> bool:
        try:
            robot.check_pose(T)
        except WorkspaceError:
            return False
        return True

    return ok


def hand_eye_auto(
    robot: Robot,
    camera: Camera,
    config: CellConfig,
    n_poses: int = 15,
    seed: int = 0,
    spec: CharucoSpec = CALIBRATION_TARGET,
    max_angle_deg: float = 30.0,
    progress: Progress | None = None,
) -> HandEyeRun:
    """Plan, move, capture and solve (see the module docstring). The robot must be connected.
    ``max_angle_deg`` bounds the plan's tilts and turns."""
    say = progress or (lambda _msg: None)
    skills.go_to_scan_pose(robot, config)
    try:
        frame, first = view_board(camera, spec)
    except BoardNotSeenError as exc:
        raise BoardNotSeenError(f"{exc} from the scan pose: put the target in its view") from None
    X0_colour = config.extrinsic.T_flange_camera @ frame.T_depth_colour
    T_base_board = robot.flange_pose() @ X0_colour @ first.T_camera_board
    # Board centre frame with z out of the printed face (toward the camera).
    T_center = T_base_board @ make_T(np.diag([1.0, -1.0, -1.0]), spec.center)
    poses = plan_poses(T_center, config, n=n_poses, seed=seed, reachable=_reachable(robot),
                       min_tilt_deg=min(12.0, max_angle_deg), max_tilt_deg=max_angle_deg,
                       max_turn_deg=max_angle_deg)
    samples: list[Sample] = []
    skipped: list[str] = []
    for k, T_target in enumerate(poses, 1):
        try:
            robot.move_to(T_target)
        except WorkspaceError as exc:
            skipped.append(f"pose {k}: {exc}")
            continue
        try:
            frame, view = view_board(camera, spec)
        except BoardNotSeenError as exc:
            skipped.append(f"pose {k}: {exc}")
            continue
        samples.append(Sample(robot.flange_pose(), view))
        say(f"pose {k}/{len(poses)}: {len(view.ids)} corners, {view.reprojection_px:.2f} px")
    result = calibrate(samples, frame.intrinsics)
    return HandEyeRun(result, samples, frame.intrinsics, frame.T_depth_colour, skipped)


def hand_eye_manual(
    robot: Robot,
    camera: Camera,
    ask: Callable[[int], bool],
    spec: CharucoSpec = CALIBRATION_TARGET,
    progress: Progress | None = None,
) -> HandEyeRun:
    """Capture where the operator puts the arm: ``ask(k)`` returns False when done."""
    say = progress or (lambda _msg: None)
    samples: list[Sample] = []
    skipped: list[str] = []
    frame: ColourFrame | None = None
    k = 0
    while ask(k + 1):
        k += 1
        try:
            frame, view = view_board(camera, spec)
        except BoardNotSeenError as exc:
            skipped.append(f"pose {k}: {exc}")
            say(f"pose {k}: board not seen, not kept")
            continue
        samples.append(Sample(robot.flange_pose(), view))
        say(f"pose {k}: {len(view.ids)} corners, {view.reprojection_px:.2f} px")
    if frame is None:
        raise BoardNotSeenError("no pose saw the ChArUco target")
    result = calibrate(samples, frame.intrinsics)
    return HandEyeRun(result, samples, frame.intrinsics, frame.T_depth_colour, skipped)


@dataclass
class BoardRun:
    """The plate pose measured from the marker, the views' spread and the views themselves."""

    T_base_plate: NDArray[np.float64]
    spread_m: float
    views: list[tuple[NDArray[np.float64], BoardView]]
    skipped: list[str] = field(default_factory=list)


def expected_plate(config: CellConfig) -> NDArray[np.float64]:
    """The configured plate pose, else the layout's (where to look for the marker)."""
    from covillm.board import T_base_plate
    from covillm.calibration.board_pose import configured_plate

    T = configured_plate(config)
    return T_base_plate(config) if T is None else T


def board_auto(
    robot: Robot,
    camera: Camera,
    config: CellConfig,
    n_views: int = 5,
    seed: int = 0,
    progress: Progress | None = None,
    max_angle_deg: float = 20.0,
) -> BoardRun:
    """Look at the board marker from ``n_views`` poses and solve ``T_base_plate`` with the
    configured extrinsic (:func:`~.board_pose.plate_from_marker`)."""
    from covillm.calibration.board_pose import T_plate_marker, plate_from_marker
    from covillm.calibration.charuco import BOARD_MARKER

    say = progress or (lambda _msg: None)
    T_center = (expected_plate(config) @ T_plate_marker(config)
                @ make_T(np.diag([1.0, -1.0, -1.0]), BOARD_MARKER.center))
    poses = plan_poses(T_center, config, n=n_views, seed=seed, distance=0.30,
                       min_tilt_deg=10.0, max_tilt_deg=max_angle_deg, max_turn_deg=max_angle_deg,
                       reachable=_reachable(robot))
    views: list[tuple[NDArray[np.float64], BoardView]] = []
    skipped: list[str] = []
    X = config.extrinsic.T_flange_camera
    for k, T_target in enumerate(poses, 1):
        try:
            robot.move_to(T_target)
            frame, view = view_board(camera, BOARD_MARKER)
        except (WorkspaceError, BoardNotSeenError) as exc:
            skipped.append(f"view {k}: {exc}")
            continue
        views.append((robot.flange_pose(), view))
        say(f"view {k}/{len(poses)}: {len(view.ids)} marker corners")
        X_colour = X @ frame.T_depth_colour
    if not views:
        raise BoardNotSeenError("the task-board marker was not seen from any view: " +
                                "; ".join(skipped[:2]))
    T_plate, spread = plate_from_marker(views, X_colour, config)
    return BoardRun(T_plate, spread, views, skipped)
