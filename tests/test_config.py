from pathlib import Path

import numpy as np
import pytest

from covillm.config import CellConfig, load_config
from covillm.errors import ConfigError


def test_defaults_are_the_papers_setup() -> None:
    cfg = load_config(None)
    assert (cfg.camera.width, cfg.camera.height) == (640, 480)
    assert cfg.robot.camera_height == pytest.approx(0.40)
    assert cfg.filters.hole_filling == 0
    T = cfg.extrinsic.T_flange_camera
    assert T.shape == (4, 4) and np.allclose(T[3], [0, 0, 0, 1])


def test_load_toml_overrides(tmp_path: Path) -> None:
    p = tmp_path / "cell.toml"
    p.write_text('[localization]\nh_m = 0.01\nsurface = "mode"\n[filters]\nspatial_alpha = 0.7\n')
    cfg = load_config(p)
    assert cfg.localization.h_m == 0.01 and cfg.localization.surface == "mode"
    assert cfg.filters.spatial_alpha == 0.7


@pytest.mark.parametrize(
    "text, field, allowed",
    [
        ("[filters]\nspatial_alpha = 3.0\n", "filters.spatial_alpha", "le 1.0"),
        ("[filters]\ntemporal_persistence = 9\n", "filters.temporal_persistence", "le 8"),
        ("[localization]\nh_m = -1\n", "localization.h_m", "gt 0.0"),
        ("[camera]\nburst = 0\n", "camera.burst", "ge 1"),
    ],
)
def test_bad_value_names_field_and_range(
    tmp_path: Path, text: str, field: str, allowed: str
) -> None:
    p = tmp_path / "cell.toml"
    p.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(p)
    assert field in str(info.value) and allowed in str(info.value)


def test_cross_field_rules(tmp_path: Path) -> None:
    p = tmp_path / "cell.toml"
    p.write_text("[localization]\nd_min = 0.9\nd_max = 0.5\n")
    with pytest.raises(ConfigError, match="d_min"):
        load_config(p)


def test_unknown_key_and_bad_toml(tmp_path: Path) -> None:
    p = tmp_path / "cell.toml"
    p.write_text("[camera]\nwidht = 640\n")
    with pytest.raises(ConfigError, match="widht"):
        load_config(p)
    p.write_text("[camera\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(p)
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "nope.toml")


def test_defaults_model_roundtrip() -> None:
    cfg = CellConfig()
    assert CellConfig.model_validate(cfg.model_dump()) == cfg
