"""End to end on the twin: scan pose → burst through the librealsense chain → localize → base frame.

Every staged part must be found, with nothing else, and its base-frame position must match the
twin's ground truth (top-face centre) to 3 mm in xy and in z.
"""

from __future__ import annotations

import numpy as np
import pytest

from covillm.catalog import load_catalog
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain
from covillm.perception.localize import localize
from covillm.robot.skills import go_to_scan_pose
from covillm.twin.cell import TwinCell

TOL_M = 0.003


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_part_is_found_within_3_mm(seed: int) -> None:
    with TwinCell(parts=load_catalog().names(), seed=seed) as cell:
        config = cell.config
        cell.robot.connect()
        go_to_scan_pose(cell.robot, config)
        with cell.camera:
            frame = capture(
                cell.camera,
                FilterChain.from_settings(config.filters),
                config.camera.burst,
                cell.robot.flange_pose(),
            )
        loc = localize(frame, config.localization, config.extrinsic.T_flange_camera)
        truth = cell.ground_truth()

    found = np.array([d.base_m for d in loc.detections], dtype=float)
    assert len(found) == len(truth), f"{len(found)} detections for {len(truth)} parts"
    used: set[int] = set()
    for part in truth:
        p = np.asarray(part.top_center)
        j = int(np.argmin(np.linalg.norm(found[:, :2] - p[:2], axis=1)))
        assert j not in used, f"{part.name} matched a detection already taken"
        used.add(j)
        xy_err = float(np.linalg.norm(found[j, :2] - p[:2]))
        z_err = abs(float(found[j, 2] - p[2]))
        assert xy_err <= TOL_M, f"{part.name}: xy error {xy_err * 1000:.2f} mm"
        assert z_err <= TOL_M, f"{part.name}: z error {z_err * 1000:.2f} mm"
