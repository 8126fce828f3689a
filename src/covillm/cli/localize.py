"""``covillm localize``: find parts in one depth capture (Algorithm 1) and write detections.json.

The command only wires things together: it builds a camera from the options, captures a burst
through the librealsense filter chain (:func:`covillm.perception.capture.capture`), runs
:func:`covillm.perception.localize.localize`, and saves ``detections.json`` and ``overlay.png``.
"""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console

from covillm.camera.base import Camera
from covillm.camera.factory import (
    ImageCameraConfig,
    RealSenseCameraConfig,
    RecordingCameraConfig,
    make_camera,
)
from covillm.cli.app import app
from covillm.config import CellConfig, LocalizationSettings, load_config
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import T_from_xyz_rpy, as_T
from covillm.perception.capture import capture
from covillm.perception.denoise import FilterChain
from covillm.perception.detections import DetectionsFile, detections_table, read_detections
from covillm.perception.localize import localize as run_localization
from covillm.perception.localize import save_localization


class Source(StrEnum):
    image = "image"
    realsense = "realsense"
    recording = "recording"


_INPUT = "Input (pick one)"
_CAPTURE = "Capture and pose"

_HELP = """Localize parts in one depth capture and write DIR/detections.json and DIR/overlay.png.

Steps (the paper's Algorithm 1): a burst of N raw depth frames goes through librealsense's
filters (depth → disparity → spatial → temporal → hole filling → depth); the last filtered frame
is kept; the background surface is found; pixels at least h_m above it form a mask; contours
within the area and aspect limits are the parts; each part's centroid pixel and median depth are
turned into camera-frame metres, and into robot base-frame metres when the flange pose is known
(Eye2Hand: p_base = T_base_flange · T_flange_camera · p_camera).

Examples:

  covillm localize --image depth.png --intrinsics intr.json --out run1

  covillm localize --source realsense --config cell.toml --out run2 --burst 15

  covillm localize --recording scan.db3 --flange-pose flange.json --out run3
"""


@app.command(help=_HELP)
def localize(
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            help="Output folder (created if missing): detections.json and overlay.png go here.",
            rich_help_panel=_CAPTURE,
        ),
    ],
    image: Annotated[
        Path | None,
        typer.Option(
            "--image",
            help="16-bit single-channel depth PNG (raw units, 0 = no depth); needs --intrinsics.",
            rich_help_panel=_INPUT,
        ),
    ] = None,
    intrinsics: Annotated[
        Path | None,
        typer.Option(
            "--intrinsics",
            help=(
                'JSON {"width", "height", "fx", "fy", "ppx", "ppy"} in pixels, optional '
                '"depth_scale" (metres per depth unit, default 0.001 = 1 mm) and "coeffs" '
                "(Brown-Conrady). Required with --image; with --source realsense it overrides "
                "the device's lens parameters."
            ),
            rich_help_panel=_INPUT,
        ),
    ] = None,
    recording: Annotated[
        Path | None,
        typer.Option(
            "--recording",
            help="librealsense recording (.db3, or .bag where the SDK reads it) played back "
            "frame by frame; it carries its own intrinsics and depth units.",
            rich_help_panel=_INPUT,
        ),
    ] = None,
    source: Annotated[
        Source | None,
        typer.Option(
            "--source",
            help="Where depth comes from: image, realsense (a live D435 over USB) or recording. "
            "Implied by --image or --recording.",
            rich_help_panel=_INPUT,
            case_sensitive=False,
        ),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(
            "--config",
            help="Cell TOML: \\[camera] stream and burst, \\[filters], \\[localization] "
            "thresholds (metres, pixels), \\[extrinsic] T_flange_camera. Defaults = the paper's "
            "setup.",
            rich_help_panel=_CAPTURE,
        ),
    ] = None,
    flange_pose: Annotated[
        Path | None,
        typer.Option(
            "--flange-pose",
            help="Flange pose in the robot base frame at capture, T_base_flange: JSON with a 4x4 "
            'matrix (metres) or {"xyz": \\[x, y, z] in metres, "rpy": \\[roll, pitch, yaw] in '
            "radians, xArm fixed-axis order}. Without it, detections have no base_m.",
            rich_help_panel=_CAPTURE,
        ),
    ] = None,
    burst: Annotated[
        int | None,
        typer.Option(
            "--burst",
            help="Frames per capture (the temporal filter needs several; the last is kept). "
            "Default: \\[camera] burst from the config (8).",
            rich_help_panel=_CAPTURE,
        ),
    ] = None,
) -> None:
    cell = load_config(config)
    n = cell.camera.burst if burst is None else burst
    if n < 1:
        raise InputError(f"--burst must be at least 1 frame, got {n}")
    T_base_flange = None if flange_pose is None else read_flange_pose(flange_pose)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} exists and is not a folder")
    camera = build_camera(_source(source, image, recording), cell, image, intrinsics, recording)
    with camera:
        check_roi(cell.localization, camera.intrinsics)
        frame = capture(camera, FilterChain.from_settings(cell.filters), n, T_base_flange)
        # the overlay is drawn on the colour aligned to depth where the source has colour
        colour = camera.read_colour(aligned=True) if cell.camera.colour else None
    result = run_localization(frame, cell.localization, cell.extrinsic.T_flange_camera)
    json_path, png_path = save_localization(result, out, None if colour is None else colour.image)
    _print_table(read_detections(json_path), json_path, png_path)


def _source(source: Source | None, image: Path | None, recording: Path | None) -> Source:
    implied = [s for s, given in ((Source.image, image), (Source.recording, recording)) if given]
    if len(implied) > 1:
        raise InputError("give either --image or --recording, not both")
    if source is None:
        if not implied:
            raise InputError(
                "no depth input: give --image PNG --intrinsics JSON, --recording FILE "
                "or --source realsense"
            )
        return implied[0]
    if implied and implied[0] != source:
        raise InputError(f"--source {source.value} conflicts with --{implied[0].value}")
    return source


def build_camera(
    source: Source,
    cell: CellConfig,
    image: Path | None,
    intrinsics: Path | None,
    recording: Path | None,
) -> Camera:
    """The camera the options describe (not started)."""
    if source is Source.image:
        if image is None:
            raise InputError("--source image needs --image PNG")
        if intrinsics is None:
            raise InputError("--image needs --intrinsics JSON (width, height, fx, fy, ppx, ppy)")
        return make_camera(ImageCameraConfig(image, Intrinsics.from_json(intrinsics)))
    if source is Source.recording:
        if recording is None:
            raise InputError("--source recording needs --recording FILE")
        if intrinsics is not None:
            raise InputError("a recording carries its own intrinsics: drop --intrinsics")
        return make_camera(RecordingCameraConfig(recording, timeout_s=cell.camera.timeout_s))
    settings = cell.camera
    if intrinsics is not None:
        settings = settings.model_copy(update={"intrinsics": Intrinsics.from_json(intrinsics)})
    return make_camera(RealSenseCameraConfig(settings))


def check_roi(settings: LocalizationSettings, intrinsics: Intrinsics) -> None:
    """``localization.roi_px`` must lie inside the frame (x1, y1 exclusive)."""
    if settings.roi_px is None:
        return
    x0, y0, x1, y1 = settings.roi_px
    if x1 > intrinsics.width or y1 > intrinsics.height:
        raise InputError(
            f"localization.roi_px ({x0}, {y0}, {x1}, {y1}) lies outside the "
            f"{intrinsics.width}x{intrinsics.height} frame"
        )


def read_flange_pose(path: Path) -> np.ndarray:
    """T_base_flange from JSON: a 4x4 matrix (m) or ``{"xyz": [m], "rpy": [rad]}``."""
    try:
        data: Any = json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise InputError(f"flange pose file not found: {path}") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"flange pose file {path} is not readable JSON: {exc}") from exc
    try:
        if isinstance(data, dict):
            if set(data) != {"xyz", "rpy"}:
                raise ValueError('expected keys "xyz" and "rpy"')
            xyz = np.asarray(data["xyz"], dtype=float)
            rpy = np.asarray(data["rpy"], dtype=float)
            if xyz.shape != (3,) or rpy.shape != (3,) or not np.all(np.isfinite([*xyz, *rpy])):
                raise ValueError("xyz and rpy must each be three finite numbers")
            return T_from_xyz_rpy(xyz.tolist(), rpy.tolist())
        return as_T(np.asarray(data, dtype=float), "T_base_flange")
    except (TypeError, ValueError) as exc:
        raise InputError(
            f'flange pose file {path}: {exc} (give a 4x4 matrix or {{"xyz": [m], "rpy": [rad]}})'
        ) from exc


def _print_table(data: DetectionsFile, json_path: Path, png_path: Path) -> None:
    table = detections_table(data)
    console = Console()
    console.print(table)
    console.print(f"wrote {json_path} and {png_path}")
