"""The pre-flight's calibration item: present, under its limits, younger than the mount."""

from __future__ import annotations

from datetime import UTC, datetime

from covillm.cell.check import check_calibration
from covillm.config import CellConfig


def _cfg(**extrinsic: object) -> CellConfig:
    cfg = CellConfig()
    for k, v in {"method": "refined", "calibrated_at": datetime(2026, 12, 10, tzinfo=UTC),
                 "residual_mm": 0.3, "residual_deg": 0.05, **extrinsic}.items():
        setattr(cfg.extrinsic, k, v)
    return cfg


def test_a_fresh_calibration_passes() -> None:
    item = check_calibration(_cfg())
    assert item.ok and "refined" in item.line() and item.line().startswith("ok")


def test_never_calibrated_fails() -> None:
    item = check_calibration(CellConfig())
    assert not item.ok and "never calibrated" in item.detail


def test_a_calibration_older_than_the_mount_fails() -> None:
    cfg = _cfg()
    cfg.camera.mount_changed_at = datetime(2026, 12, 12)  # naive: read as UTC
    item = check_calibration(cfg)
    assert not item.ok and "before the camera mount changed" in item.detail
    cfg.camera.mount_changed_at = datetime(2026, 12, 1)
    assert check_calibration(cfg).ok


def test_a_residual_over_its_limit_fails() -> None:
    assert not check_calibration(_cfg(residual_mm=2.5)).ok
    assert not check_calibration(_cfg(residual_deg=0.6)).ok
