"""Bring-up in the twin end to end: calibrate, measure the board, check, assemble Case 3."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console

from covillm.calibration.board_pose import slot_pose
from covillm.calibration.results import board_values, extrinsic_values, update_toml
from covillm.cell.check import preflight
from covillm.cell.loop import AssemblyLoop, Cell
from covillm.cell.records import RunRecord
from covillm.cell.simulated_operator import SimulatedOperator
from covillm.cell.twin_adapter import twin_loop_cell
from covillm.config import CellConfig, load_config
from covillm.planning.planner import make_planner
from covillm.products import get_product
from covillm.studies.calibration_twin import twin_board, twin_cell, twin_hand_eye
from covillm.twin.success import part_in_slot


@pytest.mark.slow
def test_calibrated_twin_assembles_case_3(tmp_path: Path) -> None:
    seed = 11
    run, record = twin_hand_eye(seed, 12, CellConfig())
    assert record["error"]["mm"] < 1.0 and record["error"]["deg"] < 0.2
    toml = tmp_path / "cell.toml"
    update_toml(toml, "extrinsic", extrinsic_values(run))
    board = twin_board(seed, load_config(toml))
    assert board["error"]["mm"] < 1.0
    update_toml(toml, "board", board_values(np.asarray(board["T_base_plate"])))
    cfg = load_config(toml)
    product = get_product(3, 1)
    parts = list(product.parts)
    with twin_cell(seed, cfg, target=False, parts=tuple(parts)) as twin:
        items = preflight(cfg, twin.camera, twin.robot)
        assert all(i.ok for i in items), "\n".join(i.line() for i in items)
        verify = twin_loop_cell(twin).verify
        cell = Cell(camera=twin.camera, robot=twin.robot,
                    slot_pose=lambda s: slot_pose(s, cfg), verify=verify, name="twin")
        operator = SimulatedOperator(lambda: [(t.name, t.top_center) for t in twin.ground_truth()],
                                     parts, random.Random(seed))
        record_run = RunRecord.create(tmp_path / "runs", kind="demo", product=product.label,
                                      planner="rules", seed=seed, parts=parts)
        result = AssemblyLoop(cell, make_planner("rules", cfg.planner), operator, cfg, record_run,
                              Console(quiet=True)).run()
        assert result.status == "success", result.message
        assert all(part_in_slot(twin.scene, p) for p in parts)
