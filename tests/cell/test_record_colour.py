"""A recording with colour as the loop's camera: the run keeps colour.png (aligned to depth) and
draws the overlay on it. The recording is the twin D435's depth + raw colour, written by
``record``; its playback, aligned by rs.align, is checked against the twin's own aligned render."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from covillm.board import slot_pose_base
from covillm.camera.base import ColourFrame
from covillm.camera.recording import RecordingCamera, record
from covillm.cell.loop import AssemblyLoop, Cell
from covillm.cell.operator import ScriptedOperator
from covillm.cell.records import RunRecord
from covillm.config import CellConfig
from covillm.planning.planner import RulesPlanner
from tests.cell.fault_harness import DoubleRobot

PARTS = ["small gear", "small rectangular pin"]
SEED = 11
FRAMES = 3


@pytest.fixture(scope="module")
def twin_recording(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, np.ndarray,
                                                                      ColourFrame]:
    """The twin at its scan pose: a 3-frame recording with colour, the flange pose, and the
    twin's aligned colour rendered from the depth origin (the reference for rs.align)."""
    from covillm.robot import skills
    from covillm.twin.cell import TwinCell

    path = tmp_path_factory.mktemp("rec") / "twin.db3"
    cfg = CellConfig()
    with TwinCell(cfg, PARTS, SEED) as twin:
        twin.robot.connect()
        skills.go_to_scan_pose(twin.robot, cfg)
        T = np.asarray(twin.robot.flange_pose(), dtype=float)
        with twin.camera as cam:
            record(cam, path, FRAMES)
            reference = cam.read_colour(aligned=True)
    return path, T, reference


def test_twin_colour_recording_aligns_like_the_twin(
    twin_recording: tuple[Path, np.ndarray, ColourFrame],
) -> None:
    path, _, reference = twin_recording
    with RecordingCamera(path) as cam:
        for _ in range(FRAMES):
            cam.read()
        raw, aligned = cam.read_colour(), cam.read_colour(aligned=True)
    assert raw is not None and aligned is not None
    assert raw.image.shape == (720, 1280, 3)  # the colour imager's own size
    np.testing.assert_allclose(raw.T_depth_colour[:3, 3], [0.015, 0.0, 0.0], atol=1e-6)
    assert aligned.image.shape == reference.image.shape == (480, 640, 3)
    assert aligned.intrinsics == reference.intrinsics
    # rs.align fills the depth pixels the narrower colour view covers (about half here)
    seen = aligned.image.any(axis=2)
    assert seen.mean() > 0.45
    diff = np.abs(aligned.image.astype(int) - reference.image.astype(int)).max(axis=2)[seen]
    # two independent noisy renders (2.5 grey levels each) agree to noise where rs.align got
    # the geometry right; edges (1 px) and occlusions are the rest
    assert np.median(diff) <= 5
    assert np.mean(diff <= 12) > 0.97
    # the flat table agrees with almost anything: judge the geometry on the edges of the parts
    # and the board (a 5 px band around strong gradients of the reference)
    grey = cv2.cvtColor(reference.image, cv2.COLOR_RGB2GRAY)
    gradient = cv2.morphologyEx(grey, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8))
    edges = seen & (cv2.dilate((gradient > 40).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0)
    assert edges.sum() > 500

    def edge_error(image: np.ndarray) -> float:
        d = np.abs(image.astype(int) - reference.image.astype(int)).max(axis=2)
        return float(np.median(d[edges]))

    good = edge_error(aligned.image)
    assert good <= 15
    # the check is sharp: 2 px off, or the raw colour merely resized to depth, fail it
    assert edge_error(np.roll(aligned.image, 2, axis=1)) > good + 4
    assert edge_error(cv2.resize(raw.image, (640, 480), interpolation=cv2.INTER_AREA)) > 40


def test_run_record_keeps_colour_and_overlays_it(
    tmp_path: Path, twin_recording: tuple[Path, np.ndarray, ColourFrame],
) -> None:
    path, T, _ = twin_recording
    cfg = CellConfig()
    cfg.camera.burst = FRAMES
    camera = RecordingCamera(path)
    robot = DoubleRobot(T)
    cell = Cell(camera=camera, robot=robot, slot_pose=lambda s: slot_pose_base(s, cfg))
    record_ = RunRecord.create(tmp_path / "runs", kind="test", product="case 1 P1")
    operator = ScriptedOperator("the small gear first, then the small rectangular pin",
                                approve=False)
    result = AssemblyLoop(cell, RulesPlanner(), operator, cfg, record_).run()
    assert result.status != "failed", result.message
    folder = result.run.folder if result.run else tmp_path
    assert (folder / "detections.json").exists()  # the run got past localize
    colour = cv2.imread(str(folder / "colour.png"), cv2.IMREAD_UNCHANGED)
    assert colour is not None and colour.shape == (480, 640, 3)
    # colour.png is the recording's last burst frame aligned to depth (BGR on disk)
    with RecordingCamera(path) as cam:
        for _ in range(FRAMES):
            cam.read()
        aligned = cam.read_colour(aligned=True)
    assert aligned is not None
    assert np.array_equal(colour[:, :, ::-1], aligned.image)
    # the overlay is drawn on it: outside the parts and below the legend banner the overlay is
    # the colour image enlarged 2x and dimmed to 55 % (the height map would be turbo colours)
    overlay = cv2.imread(str(folder / "overlay.png"))
    assert overlay.shape == (960, 1280, 3)
    expected = (cv2.resize(colour, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
                * 0.55).astype(np.uint8)
    lower = slice(480, 960)
    same = np.all(np.abs(overlay[lower].astype(int) - expected[lower].astype(int)) <= 1, axis=2)
    assert same.mean() > 0.9
