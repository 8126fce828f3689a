import json
from pathlib import Path

import numpy as np
import pytest

from covillm.errors import InputError
from covillm.geometry.eye2hand import pixel_to_base
from covillm.geometry.intrinsics import Intrinsics, d435_640x480
from covillm.geometry.transforms import T_from_xyz_rpy, invert, transform_point


def test_deproject_matches_pinhole_formula() -> None:
    K = d435_640x480()
    p = K.deproject([[400.0, 100.0]], [0.4])[0]
    assert np.allclose(p, [(400 - K.ppx) / K.fx * 0.4, (100 - K.ppy) / K.fy * 0.4, 0.4])


def test_project_inverts_deproject_with_distortion() -> None:
    K = Intrinsics(
        width=640,
        height=480,
        fx=600,
        fy=610,
        ppx=322,
        ppy=241,
        coeffs=(0.1, -0.05, 0.001, 0.002, 0.0),
    )
    rng = np.random.default_rng(1)
    uv = rng.uniform([50, 50], [590, 430], size=(50, 2))
    z = rng.uniform(0.3, 0.8, size=50)
    pts = K.deproject(uv, z)
    assert np.allclose(K.project(pts), uv, atol=1e-3)
    # distortion matters: the undistorted ray differs from the plain pinhole one
    plain = K.model_copy(update={"coeffs": (0.0,) * 5})
    assert np.abs(plain.deproject(uv, z) - pts).max() > 1e-3


def test_eye2hand_against_known_scene() -> None:
    K = d435_640x480()
    T_base_flange = T_from_xyz_rpy([0.4, 0.0, 0.45], [np.pi, 0.0, 0.3])
    T_flange_camera = T_from_xyz_rpy([0.06, 0.0, 0.02], [0.0, 0.0, np.pi / 2])
    p_base = np.array([0.43, -0.05, 0.02])
    p_cam = transform_point(invert(T_base_flange @ T_flange_camera), p_base)
    uv = K.project(p_cam[None])
    out = pixel_to_base(K, uv, [p_cam[2]], T_base_flange, T_flange_camera)[0]
    assert np.allclose(out, p_base, atol=1e-9)


def test_scaled_keeps_field_of_view() -> None:
    K = d435_640x480().scaled(1280, 960)
    assert K.fx == pytest.approx(768.0)
    assert K.ppx == pytest.approx(640.0)


def test_from_json_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not found"):
        Intrinsics.from_json(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="not readable JSON"):
        Intrinsics.from_json(bad)
    missing = tmp_path / "missing.json"
    missing.write_text(json.dumps({"width": 640, "height": 480, "fx": 384}))
    with pytest.raises(InputError, match="fy"):
        Intrinsics.from_json(missing)
    outside = tmp_path / "outside.json"
    outside.write_text(
        json.dumps({"width": 640, "height": 480, "fx": 384, "fy": 384, "ppx": 700, "ppy": 240})
    )
    with pytest.raises(InputError, match="principal point"):
        Intrinsics.from_json(outside)


def test_round_trip_json(tmp_path: Path) -> None:
    K = d435_640x480()
    K.to_json(tmp_path / "k.json")
    assert Intrinsics.from_json(tmp_path / "k.json") == K
