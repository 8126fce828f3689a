"""Writing a calibration into the cell TOML keeps the rest of the file, and loads back."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from covillm.calibration.results import board_values, update_toml
from covillm.config import load_config
from covillm.geometry.transforms import T_from_xyz_rpy


def test_update_keeps_other_sections_and_loads(tmp_path: Path) -> None:
    p = tmp_path / "cell.toml"
    p.write_text('# my cell\n[robot]\nip = "10.0.0.9"  # the lab arm\n')
    update_toml(p, "extrinsic", {"translation": [0.07, 0.0, 0.03], "rpy": [0.0, 0.0, 0.01],
                                 "method": "refined", "residual_mm": 0.2, "residual_deg": 0.03,
                                 "calibrated_at": datetime(2026, 12, 1, tzinfo=UTC)})
    update_toml(p, "board", board_values(T_from_xyz_rpy([0.2, -0.4, 0.025], [0, 0, 0.1])))
    text = p.read_text()
    assert "# my cell" in text and "# the lab arm" in text
    cfg = load_config(p)
    assert cfg.robot.ip == "10.0.0.9"
    assert cfg.extrinsic.method == "refined"
    assert cfg.extrinsic.translation == (0.07, 0.0, 0.03)
    assert cfg.board.xyz == (0.2, -0.4, 0.025)
    assert cfg.board.measured_at is not None
