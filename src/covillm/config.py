"""The cell configuration: one TOML file, validated with pydantic, every tunable with its range.

Defaults describe the paper's setup: a D435 streaming depth at 640x480, held by an xArm 6 so the
camera is 400 mm above the background surface. Lengths are metres, angles radians, times seconds.
``load_config(path)`` raises :class:`~covillm.errors.ConfigError` naming the field and the allowed
range when a value is wrong.
"""

from __future__ import annotations

import math
import tomllib
from datetime import datetime
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from covillm.errors import ConfigError, describe_validation
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import T_from_xyz_rpy


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class CameraSettings(_Section):
    """Depth stream of the D435 (live) and the burst a capture takes."""

    width: int = Field(640, ge=64, le=1280)
    height: int = Field(480, ge=48, le=800)
    fps: int = Field(30, ge=6, le=90)
    serial: str | None = Field(None, description="serial number; None takes the first D4xx found")
    burst: int = Field(8, ge=1, le=120, description="frames per capture; the last is kept")
    timeout_s: float = Field(2.0, gt=0, le=60, description="wait for one frame before giving up")
    intrinsics: Intrinsics | None = Field(None, description="override the device's intrinsics")
    colour: bool = Field(True, description="also stream colour (aligned to depth for the run)")
    colour_width: int = Field(1280, ge=320, le=1920, description="colour stream for calibration")
    colour_height: int = Field(720, ge=240, le=1080)
    mount_changed_at: datetime | None = Field(
        None, description="when the camera mount last changed; a calibration must be younger"
    )


class FilterSettings(_Section):
    """librealsense post-processing blocks (Algorithm 1, step 1). Ranges are the SDK's."""

    disparity: bool = Field(True, description="filter in disparity space (depth→disparity→depth)")
    spatial_alpha: float = Field(0.5, ge=0.25, le=1.0)
    spatial_delta: float = Field(20.0, ge=1.0, le=50.0)
    spatial_magnitude: int = Field(2, ge=1, le=5)
    spatial_hole_fill: int = Field(0, ge=0, le=5)
    temporal_alpha: float = Field(0.4, ge=0.0, le=1.0)
    temporal_delta: float = Field(20.0, ge=1.0, le=100.0)
    temporal_persistence: int = Field(3, ge=0, le=8)
    hole_filling: int = Field(0, ge=0, le=2, description="0 fill-from-left, 1 farthest, 2 nearest")


class LocalizationSettings(_Section):
    """Binary mask and object extraction (Algorithm 1, steps 2 and 3)."""

    roi_px: tuple[int, int, int, int] | None = Field(
        None, description="x0, y0, x1, y1 in pixels (x1, y1 exclusive); None = whole image"
    )
    d_min: float = Field(0.15, ge=0.0, le=10.0, description="nearest valid depth (m)")
    d_max: float = Field(1.2, gt=0.0, le=10.0, description="farthest valid depth (m)")
    bin_width: float = Field(0.002, gt=0.0, le=0.05, description="histogram bin width (m)")
    h_m: float = Field(0.008, gt=0.0, le=0.2, description="minimum object height h_m (m)")
    surface: Literal["plane", "mode"] = Field(
        "plane", description="plane: RANSAC table plane; mode: the paper's constant depth d_s"
    )
    plane_iterations: int = Field(200, ge=10, le=5000)
    plane_inlier_m: float = Field(0.004, gt=0.0, le=0.05)
    plane_seed_band_m: float = Field(0.03, gt=0.0, le=0.5)
    plane_bowl: bool = Field(
        True, description="also fit a quadratic bend of the table (sensor bowl, sagging table)"
    )
    plane_max_count: int = Field(
        4, ge=1, le=8, description="the table + up to this many − 1 tilted walls; 1 = table only"
    )
    plane_min_support: float = Field(
        0.06, gt=0.0, le=1.0, description="a wall plane must hold this fraction of valid pixels"
    )
    plane_min_angle: float = Field(
        0.175, gt=0.0, le=1.571, description="a wall is tilted at least this much (rad)"
    )
    morph_open_px: int = Field(3, ge=0, le=31, description="opening kernel; 0 disables")
    step_split_m: float = Field(
        0.008, ge=0.0, le=0.5, description="split touching parts at depth steps above this; 0 off"
    )
    step_window_px: int = Field(3, ge=2, le=15, description="window the depth step is taken over")
    split_min_px: float = Field(
        150.0, ge=1.0, description="smallest piece split off (px at 640x480); smaller stay joined"
    )
    area_min_px: float = Field(30.0, ge=0.0, description="A_min at 640x480")
    area_max_px: float = Field(40000.0, gt=0.0, description="A_max at 640x480")
    aspect_max: float = Field(6.0, ge=1.0, le=100.0, description="α_max = max(w,h)/min(w,h)")
    reference_focal_px: float = Field(
        384.0, gt=0.0, description="fx of the 640x480 D435 the pixel sizes above are given for"
    )
    border_max_fraction: float = Field(
        0.2, ge=0.0, le=1.0, description="drop regions with more of their outline on the ROI edge"
    )
    centroid: Literal["top", "contour"] = Field(
        "top", description="top: centre and depth of the top face; contour: the paper's moments"
    )
    top_band_m: float = Field(
        0.002, gt=0.0, le=0.1, description="top face = pixels within this of the object's top"
    )
    supports: bool = Field(
        True, description="find raised supports (platforms, trays) and measure parts from them"
    )
    support_min_area_m2: float = Field(
        0.02, gt=0.0, le=10.0,
        description="a support's flat top covers at least this (m²; the biggest catalog part "
        "covers 0.003 m², a sugar box on the real frames 0.0135 m²)",
    )
    support_inlier_m: float = Field(
        0.004, gt=0.0, le=0.05, description="a support pixel lies within this of its plane (m)"
    )
    support_max_tilt: float = Field(
        0.26, ge=0.0, le=1.571, description="a support is tilted at most this from the table (rad)"
    )
    shape_split: bool = Field(
        True, description="separate touching parts by shape (watershed on the distance transform)"
    )
    shape_neck_ratio: float = Field(
        0.8, gt=0.0, le=1.0,
        description="split where the neck's half-width is below this share of the smaller "
        "part's (0.8: chosen on twin seeds 100-105, not on the reported seeds)",
    )

    @model_validator(mode="after")
    def _ordered(self) -> LocalizationSettings:
        if self.d_min >= self.d_max:
            raise ValueError(f"d_min ({self.d_min}) must be below d_max ({self.d_max})")
        if self.area_min_px >= self.area_max_px:
            raise ValueError("area_min_px must be below area_max_px")
        if self.roi_px is not None:
            x0, y0, x1, y1 = self.roi_px
            if not (0 <= x0 < x1 and 0 <= y0 < y1):
                raise ValueError(f"roi_px {self.roi_px} must satisfy 0 <= x0 < x1 and 0 <= y0 < y1")
        return self


class ExtrinsicSettings(_Section):
    """``T_flange_camera``: the depth camera's pose in the flange frame (hand-eye result)."""

    translation: tuple[float, float, float] = Field(
        (0.075, 0.0, 0.030),
        description="camera origin in the flange frame (m); default: D435 beside the G2",
    )
    rpy: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="roll, pitch, yaw of the camera axes in the flange frame (rad)"
    )

    method: str | None = Field(None, description="hand-eye method that gave the value")
    calibrated_at: datetime | None = Field(None, description="when the hand-eye ran")
    residual_mm: float | None = Field(None, ge=0, description="AX = XB residual (mm)")
    residual_deg: float | None = Field(None, ge=0, description="AX = XB residual (degrees)")
    reprojection_px: float | None = Field(None, ge=0, description="RMS reprojection (px)")
    max_residual_mm: float = Field(2.0, gt=0, le=50, description="check: residual limit (mm)")
    max_residual_deg: float = Field(0.5, gt=0, le=10, description="check: residual limit (°)")
    max_spread_mm: float = Field(
        2.0, gt=0, le=50, description="check: board marker seen from the check poses agrees"
    )

    @property
    def T_flange_camera(self) -> np.ndarray:
        return T_from_xyz_rpy(self.translation, self.rpy)


class BoardSettings(_Section):
    """The task board's plate frame in the base frame, and the marker fixed on the plate.

    ``xyz``/``rpy`` come from ``covillm calibrate board``; left unset, the twin's layout
    (``data/cell.toml``) is used. The slots follow from the pose (catalog positions in the
    plate frame). The marker (a 4 x 4 ChArUco, ids 50–57) lies on the plate top face, face up,
    its printed top-left corner at ``marker_xy`` in the plate frame, turned ``marker_yaw``.
    """

    xyz: tuple[float, float, float] | None = Field(None, description="plate origin in base (m)")
    rpy: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="plate axes (rad)")
    measured_at: datetime | None = None
    marker_xy: tuple[float, float] = Field((0.106, 0.358), description="in the plate frame (m)")
    marker_yaw: float = Field(0.0, ge=-3.1416, le=3.1416)


class RobotSettings(_Section):
    """The arm, its safety limits and the scan pose."""

    ip: str = Field("192.168.1.185", description="xArm controller address")
    speed_max: float = Field(0.10, gt=0.0, le=1.0, description="TCP speed cap (m/s)")
    accel_max: float = Field(0.5, gt=0.0, le=5.0, description="TCP acceleration cap (m/s²)")
    workspace_min: tuple[float, float, float] = Field((0.10, -0.45, 0.0))
    workspace_max: tuple[float, float, float] = Field((0.70, 0.45, 0.65))
    surface_z: float = Field(
        0.0, ge=-0.5, le=0.5, description="background surface height in base (m)"
    )
    camera_height: float = Field(
        0.40, ge=0.15, le=1.0, description="scan: camera above surface (m)"
    )
    scan_xy: tuple[float, float] = Field(
        (0.38, 0.20), description="scan: camera above this point (the staging area's centre)"
    )
    gripper_length: float = Field(
        0.172, gt=0.0, le=0.4, description="flange face to fingertips along the flange z (m)"
    )
    approach_height: float = Field(
        0.08, ge=0.01, le=0.3, description="pre-grasp/place clearance (m)"
    )
    joint_ranges: tuple[tuple[float, float], ...] | None = Field(
        None, description="reduced joint ranges (rad): one [min, max] per joint J1…J6, set on "
        "the controller's reduced mode; None = the arm's own ranges"
    )

    @model_validator(mode="after")
    def _box(self) -> RobotSettings:
        if any(lo >= hi for lo, hi in zip(self.workspace_min, self.workspace_max, strict=True)):
            raise ValueError("workspace_min must be below workspace_max on every axis")
        if self.joint_ranges is not None:
            if len(self.joint_ranges) != 6:
                raise ValueError(f"joint_ranges needs 6 [min, max] pairs (J1…J6), got "
                                 f"{len(self.joint_ranges)}")
            for k, (lo, hi) in enumerate(self.joint_ranges, 1):
                if not -2 * math.pi <= lo < hi <= 2 * math.pi:
                    raise ValueError(f"joint_ranges J{k}: need -2π ≤ min < max ≤ 2π rad, got "
                                     f"[{lo}, {hi}]")
        return self


DEFAULT_ADAPTER_DIR = "adapters/smollm2-lora"  # where `covillm finetune local` writes


class PlannerSettings(_Section):
    """Which planner turns the operator's words into a plan, and how the LLMs are reached."""

    planner: Literal["rules", "openai", "local", "local-ft", "local-ft-gguf", "auto"] = "rules"
    openai_model: str = "gpt-4.1-mini"
    base_url: str | None = Field(None, description="OpenAI-compatible server, e.g. Ollama or vLLM")
    local_model_path: str | None = Field(None, description="GGUF file; None = SmolLM2 from PyPI")
    finetuned_adapter: str | None = Field(
        None, description="LoRA adapter dir for planner local-ft; None = adapters/smollm2-lora"
    )
    timeout_s: float = Field(30.0, gt=0, le=600)
    threads: int = Field(2, ge=1, le=64, description="llama.cpp threads of local-ft-gguf")
    retries: int = Field(2, ge=0, le=10)
    clarify_margin: float = Field(
        2.5, ge=0, le=50,
        description="local-ft: nats by which asking back must beat planning at the reply's "
        "opening (2.5: no solvable tuning scene asked, for the README's adapter recipe)",
    )
    trust_memory: bool = Field(
        False, description="classify from the memory of components without the operator's yes"
    )


class CellConfig(_Section):
    camera: CameraSettings = Field(default_factory=CameraSettings)
    filters: FilterSettings = Field(default_factory=FilterSettings)
    localization: LocalizationSettings = Field(default_factory=LocalizationSettings)
    extrinsic: ExtrinsicSettings = Field(default_factory=ExtrinsicSettings)
    robot: RobotSettings = Field(default_factory=RobotSettings)
    board: BoardSettings = Field(default_factory=BoardSettings)
    planner: PlannerSettings = Field(default_factory=PlannerSettings)


def parse_config(data: dict[str, Any]) -> CellConfig:
    try:
        return CellConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(describe_validation(exc, "config")) from exc


def load_config(path: str | Path | None = None) -> CellConfig:
    """Read and validate a cell TOML file; ``None`` gives the defaults."""
    if path is None:
        return CellConfig()
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError as exc:
        raise ConfigError(f"config file not found: {path}") from exc
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"config file {path} is not valid TOML: {exc}") from exc
    try:
        return parse_config(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
