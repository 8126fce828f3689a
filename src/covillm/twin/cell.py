"""The whole twin cell behind the hardware interfaces: scene, arm, flange camera, ground truth.

``TwinCell(config, parts, seed)`` compiles the scene with ``parts`` staged from ``seed``, puts a
:class:`~covillm.twin.arm.TwinArm` (a :class:`~covillm.robot.base.Robot`) on it and a
:class:`~covillm.twin.depth_sensor.SimulatedD435` (a :class:`~covillm.camera.base.Camera`) on the
flange's ``camera_optical`` site. The assembly loop and the benchmarks take ``.robot`` and
``.camera`` exactly as they would take the real arm and camera; only :meth:`ground_truth` is
twin-only: each staged part's top-face centre in the base frame,

    p_top = T_base_part · [0, 0, H, 1]ᵀ

with the part frame's origin at its bottom-face centre, z along its axis, and H its height as
staged (a gear's thickness, a pin's length).

:func:`write_scan` saves what the camera sees from the scan pose in the formats ``covillm
localize`` reads, next to the ground truth, so the twin can be checked from the command line.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.calibration.charuco import CALIBRATION_TARGET
from covillm.camera.recording import RecordingWriter
from covillm.catalog import load_catalog
from covillm.config import CellConfig, ExtrinsicSettings
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics, d435_640x480
from covillm.geometry.transforms import transform_point
from covillm.robot.skills import go_to_scan_pose
from covillm.twin.arm import TwinArm
from covillm.twin.charuco_target import add_board_marker, add_charuco, set_camera_mount
from covillm.twin.colour import ColourModel, SimulatedD435Colour
from covillm.twin.depth_sensor import D435ErrorModel, SimulatedD435
from covillm.twin.scene import TwinScene, build_scene


@dataclass(frozen=True)
class PartTruth:
    """Where a staged part really is: its top-face centre in the base frame (m)."""

    name: str
    top_center: tuple[float, float, float]


def camera_intrinsics(config: CellConfig) -> Intrinsics:
    """The twin D435's intrinsics: the config's override, else the typical D435 at its size."""
    cam = config.camera
    if cam.intrinsics is not None:
        return cam.intrinsics
    typical = d435_640x480()
    if (cam.width, cam.height) == (typical.width, typical.height):
        return typical
    return typical.scaled(cam.width, cam.height)


class TwinCell:
    """Scene + arm + flange camera of one staged twin cell."""

    def __init__(
        self,
        config: CellConfig | None = None,
        parts: Sequence[str] = (),
        seed: int = 0,
        error: D435ErrorModel | None = None,
        camera_mount: NDArray[np.float64] | None = None,
        target: NDArray[np.float64] | None = None,
        colour_model: ColourModel | None = None,
        scene: TwinScene | None = None,
    ) -> None:
        """``camera_mount``: where the camera really is on the flange (``T_flange_camera``); by
        default where the config says. The config keeps believing its own value.
        ``target``: put the hand-eye ChArUco target on the table at ``T_base_board``."""
        self.config = config or CellConfig()
        self.seed = int(seed)
        extras = [lambda spec: add_board_marker(spec, self.config)]
        if target is not None:
            T_target = np.asarray(target, dtype=float)
            extras.append(lambda spec: add_charuco(spec, CALIBRATION_TARGET, T_target, "target"))
        self.T_base_target = None if target is None else np.asarray(target, dtype=float)
        # a scene built elsewhere (e.g. twin.supports: a platform or tray) replaces the staging
        self.scene: TwinScene = scene or build_scene(parts, self.seed, self.config, extras=extras)
        self.T_flange_camera_nominal = ExtrinsicSettings().T_flange_camera
        self.T_flange_camera_truth = (self.config.extrinsic.T_flange_camera if camera_mount is None
                                      else np.asarray(camera_mount, dtype=float))
        if camera_mount is not None:
            set_camera_mount(self.scene.model, self.scene.data, self.T_flange_camera_truth)
        self.arm = TwinArm(self.scene, self.config)
        self.sensor = SimulatedD435Colour(
            self.scene.model,
            self.scene.data,
            intrinsics=camera_intrinsics(self.config),
            error=error,
            seed=self.seed,
            colour_model=colour_model,
            colour_seed=self.seed,
        )

    @property
    def robot(self) -> TwinArm:
        return self.arm

    @property
    def T_base_plate(self) -> NDArray[np.float64]:
        """The task board's true plate pose (the twin's layout)."""
        return self.scene.T_base_plate

    @property
    def camera(self) -> SimulatedD435:
        return self.sensor

    @property
    def parts(self) -> tuple[str, ...]:
        return self.scene.parts

    def ground_truth(self) -> list[PartTruth]:
        """Each staged part's top-face centre in the base frame, from the simulation state."""
        catalog = load_catalog()
        out = []
        for name in self.scene.parts:
            height = catalog.get(name).standing_height
            p = transform_point(self.scene.part_pose(name), np.array([0.0, 0.0, height]))
            out.append(PartTruth(name, (float(p[0]), float(p[1]), float(p[2]))))
        return out

    def close(self) -> None:
        """Stop the camera, free its GL context and release the arm."""
        self.sensor.close()
        self.arm.disconnect()

    def __enter__(self) -> TwinCell:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def write_scan(cell: TwinCell, out_dir: str | Path, burst: int | None = None) -> dict[str, Path]:
    """Move to the scan pose, take a raw burst, and write it with the truth into ``out_dir``.

    Files: ``depth.png`` (the burst's last raw frame, 16-bit depth units), ``intrinsics.json``,
    ``flange_pose.json`` (4x4 ``T_base_flange``, m), ``truth.json`` (each part's top-face centre
    in the base frame) and ``scan.db3`` (the whole raw burst, a librealsense recording).
    """
    n = cell.config.camera.burst if burst is None else int(burst)
    if n < 1:
        raise InputError(f"burst must be at least 1 frame, got {n}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"output path {out} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {out}: {exc}") from exc
    paths = {k: out / f for k, f in (
        ("depth", "depth.png"), ("intrinsics", "intrinsics.json"),
        ("flange_pose", "flange_pose.json"), ("truth", "truth.json"), ("recording", "scan.db3"),
    )}  # fmt: skip
    cell.robot.connect()
    go_to_scan_pose(cell.robot, cell.config)
    T_base_flange = cell.robot.flange_pose()
    camera = cell.camera
    last: np.ndarray | None = None
    with camera, RecordingWriter(paths["recording"], camera.intrinsics) as writer:
        for _ in range(n):
            frame = camera.read()
            writer.write(frame)
            last = np.array(np.asanyarray(frame.get_data()), dtype=np.uint16, copy=True)
    assert last is not None
    if not cv2.imwrite(str(paths["depth"]), last):
        raise InputError(f"cannot write {paths['depth']}")
    camera.intrinsics.to_json(paths["intrinsics"])
    paths["flange_pose"].write_text(json.dumps(T_base_flange.tolist(), indent=2) + "\n")
    truth = {
        "seed": cell.seed,
        "frame": "robot base (m); top-face centre of each staged part",
        "T_base_camera": camera.T_world_camera().tolist(),
        "parts": [
            {"name": t.name, "top_center_m": list(t.top_center)} for t in cell.ground_truth()
        ],
    }
    paths["truth"].write_text(json.dumps(truth, indent=2) + "\n")
    return paths
