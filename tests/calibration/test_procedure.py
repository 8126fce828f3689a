"""The manual capture path on the twin: the operator's poses, a pose without the board skipped."""

from __future__ import annotations

import numpy as np

from covillm.calibration.charuco import CALIBRATION_TARGET
from covillm.calibration.handeye import pose_error
from covillm.calibration.poses import plan_poses
from covillm.calibration.procedure import hand_eye_manual
from covillm.config import CellConfig
from covillm.geometry.transforms import make_T
from covillm.studies.calibration_twin import twin_cell


def test_manual_capture_solves_and_skips_a_blind_pose() -> None:
    cfg = CellConfig()
    with twin_cell(3, cfg) as twin:
        twin.robot.connect()
        assert twin.T_base_target is not None
        center = twin.T_base_target @ make_T(np.diag([1.0, -1.0, -1.0]), CALIBRATION_TARGET.center)
        poses = plan_poses(center, cfg, n=8, seed=3)
        away = make_T(np.diag([1.0, -1.0, -1.0]), [0.45, -0.30, 0.40])  # looks at the bare table
        plan = [*poses[:4], away, *poses[4:]]

        def ask(k: int) -> bool:  # the operator moves the arm, then presses Enter
            if k > len(plan):
                return False
            twin.robot.move_to(plan[k - 1])
            return True

        run = hand_eye_manual(twin.robot, twin.camera, ask)
        assert len(run.samples) == 8 and len(run.skipped) == 1 and "pose 5" in run.skipped[0]
        mm, deg = pose_error(run.T_flange_camera, twin.T_flange_camera_truth)
        assert mm < 1.0 and deg < 0.2
