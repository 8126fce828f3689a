"""Calibration results on disk: ``calibration.json`` and the cell TOML's ``[extrinsic]``.

``calibration.json`` holds the kept ``T_flange_camera`` (depth camera, 4x4, m), the method, every
method's extrinsic and scores, the per-view reprojection errors and the target's base pose.
When the truth is known (the twin) it also holds ``T_flange_camera_truth``,
``T_flange_camera_nominal`` and each estimate's error in mm and degrees.

The TOML is updated in place with tomlkit (comments and other sections kept).
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import tomlkit
from numpy.typing import NDArray

from covillm.calibration.handeye import pose_error
from covillm.calibration.procedure import HandEyeRun
from covillm.errors import InputError
from covillm.geometry.transforms import xyz_rpy_from_T


def _errors(T: NDArray[np.float64], truth: NDArray[np.float64]) -> dict[str, float]:
    mm, deg = pose_error(T, truth)
    return {"mm": mm, "deg": deg}


def calibration_record(
    run: HandEyeRun,
    truth: NDArray[np.float64] | None = None,
    nominal: NDArray[np.float64] | None = None,
    extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    res = run.result
    methods: dict[str, Any] = {}
    for name, m in res.methods.items():
        X = run.method_extrinsic(m)
        entry: dict[str, Any] = {
            "T_flange_camera": None if X is None else X.tolist(),
            "residual_mm": m.residual_mm, "residual_deg": m.residual_deg,
            "reprojection_px": m.reprojection_px, "error": m.error,
        }
        if truth is not None and X is not None:
            entry["error_vs_truth"] = _errors(X, truth)
        methods[name] = entry
    out: dict[str, Any] = {
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "frame": "T_flange_camera: the depth camera's optical frame in the flange frame (m)",
        "method": res.method,
        "n_poses": len(run.samples),
        "T_flange_camera": run.T_flange_camera.tolist(),
        "residual_mm": res.kept.residual_mm,
        "residual_deg": res.kept.residual_deg,
        "reprojection_px": res.kept.reprojection_px,
        "per_view_reprojection_px": res.per_view_px,
        "T_base_target": res.T_base_board.tolist(),
        "T_depth_colour": run.T_depth_colour.tolist(),
        "colour_intrinsics": run.colour_intrinsics.model_dump(),
        "skipped": run.skipped,
        "methods": methods,
    }
    if truth is not None:
        out["T_flange_camera_truth"] = truth.tolist()
        out["error"] = _errors(run.T_flange_camera, truth)
    if nominal is not None:
        out["T_flange_camera_nominal"] = nominal.tolist()
        if truth is not None:
            out["nominal_error"] = _errors(nominal, truth)
    out.update(extra or {})
    return out


def write_json(path: Path, record: dict[str, Any]) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(record, indent=2) + "\n")
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc}") from exc


def _load_toml(path: Path) -> tomlkit.TOMLDocument:
    if not path.exists():
        return tomlkit.document()
    try:
        return tomlkit.parse(path.read_text())
    except Exception as exc:  # tomlkit raises its own parse errors
        raise InputError(f"{path} is not valid TOML: {exc}") from exc


def update_toml(path: Path, section: str, values: dict[str, Any]) -> None:
    """Set ``values`` in ``[section]`` of the TOML at ``path`` (created if missing)."""
    doc = _load_toml(path)
    table = doc.get(section)
    if table is None:
        table = tomlkit.table()
        doc[section] = table
    for k, v in values.items():
        table[k] = v
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(tomlkit.dumps(doc))
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc}") from exc


def extrinsic_values(run: HandEyeRun) -> dict[str, Any]:
    xyz, rpy = xyz_rpy_from_T(run.T_flange_camera)
    k = run.result.kept
    return {
        "translation": [round(v, 7) for v in xyz],
        "rpy": [round(v, 7) for v in rpy],
        "method": run.result.method,
        "calibrated_at": datetime.now(UTC).replace(microsecond=0),
        "residual_mm": round(k.residual_mm, 4),
        "residual_deg": round(k.residual_deg, 4),
        "reprojection_px": round(k.reprojection_px, 4),
    }


def board_values(T_base_plate: NDArray[np.float64]) -> dict[str, Any]:
    xyz, rpy = xyz_rpy_from_T(T_base_plate)
    return {"xyz": [round(v, 7) for v in xyz], "rpy": [round(v, 7) for v in rpy],
            "measured_at": datetime.now(UTC).replace(microsecond=0)}
