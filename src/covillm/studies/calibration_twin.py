"""Calibration in the twin, where the truth is known: the same procedures as on the cell.

:func:`twin_cell` builds a cell whose camera mount is off its nominal pose by the seed's offset
(:func:`~covillm.twin.charuco_target.mount_offset`, up to 5 mm and 2°) with the hand-eye target
on the table at the scan point. :func:`twin_hand_eye` runs :func:`~covillm.calibration.procedure.
hand_eye_auto` on it and returns the calibration record with the truth and the errors.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from covillm.calibration.charuco import CALIBRATION_TARGET
from covillm.calibration.handeye import pose_error
from covillm.calibration.procedure import HandEyeRun, Progress, board_auto, hand_eye_auto
from covillm.calibration.results import calibration_record
from covillm.config import CellConfig, ExtrinsicSettings
from covillm.twin.cell import TwinCell
from covillm.twin.charuco_target import mount_offset, table_target_pose
from covillm.twin.colour import ColourModel


def twin_cell(seed: int, config: CellConfig | None = None, target: bool = True,
              colour_model: ColourModel | None = None, parts: tuple[str, ...] = (),
              mount: bool = True, scene_seed: int | None = None) -> TwinCell:
    """The seed's twin: camera mount off by ``mount_offset(seed)``; parts staged from
    ``scene_seed`` (default: the same seed)."""
    cfg = config or CellConfig()
    T_target = (table_target_pose(CALIBRATION_TARGET, cfg.robot.scan_xy, cfg.robot.surface_z)
                if target else None)
    # The physical camera: the design's mount (the default extrinsic) off by the seed's offset,
    # whatever the config believes.
    truth = ExtrinsicSettings().T_flange_camera @ mount_offset(seed) if mount else None
    return TwinCell(cfg, parts, seed if scene_seed is None else scene_seed, camera_mount=truth,
                    target=T_target, colour_model=colour_model)


def twin_hand_eye(seed: int, n_poses: int = 15, config: CellConfig | None = None,
                  colour_model: ColourModel | None = None, target: bool = True,
                  max_angle_deg: float = 30.0, progress: Progress | None = None
                  ) -> tuple[HandEyeRun, dict[str, Any]]:
    """Calibrate the seed's twin; the record holds estimate, truth, nominal and errors."""
    with twin_cell(seed, config, target, colour_model) as twin:
        twin.robot.connect()
        run = hand_eye_auto(twin.robot, twin.camera, twin.config, n_poses, seed,
                            max_angle_deg=max_angle_deg, progress=progress)
        assert twin.T_base_target is not None
        t_mm, t_deg = pose_error(run.result.T_base_board, twin.T_base_target)
        record = calibration_record(
            run, twin.T_flange_camera_truth, twin.T_flange_camera_nominal,
            {"twin": {"seed": seed, "target_error": {"mm": t_mm, "deg": t_deg}}},
        )
    return run, record


def twin_board(seed: int, config: CellConfig, n_views: int = 5,
               progress: Progress | None = None) -> dict[str, Any]:
    """Measure the board pose in the seed's twin with ``config``'s extrinsic; errors vs truth."""
    with twin_cell(seed, config, target=False) as twin:
        twin.robot.connect()
        run = board_auto(twin.robot, twin.camera, twin.config, n_views, seed, progress)
        truth = twin.T_base_plate
        mm, deg = pose_error(run.T_base_plate, truth)
        # Where the slots go wrong: the farthest plate corner's displacement.
        w = 0.384
        corners = np.array([[0, 0, 0, 1], [w, 0, 0, 1], [0, w, 0, 1], [w, w, 0, 1]], float)
        worst = float(np.max(np.linalg.norm((run.T_base_plate @ corners.T - truth @ corners.T)[:3],
                                            axis=0))) * 1000
    return {"T_base_plate": run.T_base_plate.tolist(), "T_base_plate_truth": truth.tolist(),
            "error": {"mm": mm, "deg": deg, "corner_mm": worst},
            "spread_mm": run.spread_m * 1000, "views": len(run.views), "skipped": run.skipped}
