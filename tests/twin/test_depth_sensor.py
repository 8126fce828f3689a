"""The twin's D435: exact pinhole rendering and each property of the error model."""

from __future__ import annotations

import mujoco
import numpy as np
import pyrealsense2 as rs
import pytest

from covillm.camera.base import CameraError
from covillm.geometry.intrinsics import Intrinsics, d435_640x480
from covillm.twin.depth_sensor import D435ErrorModel, DepthRenderer, SimulatedD435

HEIGHT = 0.40
BLOCK_TOP = 0.05


def _scene(block: bool = False, disc: tuple[float, float, float] | None = None) -> str:
    extra = ""
    if block:
        extra += f'<geom type="box" size="0.03 0.03 {BLOCK_TOP / 2}" pos="0 0 {BLOCK_TOP / 2}"/>'
    if disc is not None:
        x, y, z = disc
        extra += f'<geom type="cylinder" size="0.012 0.0005" pos="{x} {y} {z}"/>'
    # The optical frame looks straight down: +z_opt = -z_world, +x_opt = +x_world, +y_opt = -y.
    return f"""
    <mujoco>
      <worldbody>
        <geom type="plane" size="2 2 0.1"/>
        {extra}
        <body name="flange" mocap="true" pos="0 0 {HEIGHT}">
          <site name="camera_optical" quat="0 1 0 0"/>
        </body>
        <camera name="d435" pos="0 0 1"/>
      </worldbody>
    </mujoco>"""


def _model(**kw: object) -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_string(_scene(**kw))  # type: ignore[arg-type]
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _exact() -> D435ErrorModel:
    return D435ErrorModel(subpixel=0.0, dropout=0.0, stereo_shadow=False)


def test_plane_reads_its_distance_at_every_corner() -> None:
    model, data = _model()
    cam = SimulatedD435(model, data)
    z = cam.true_depth()
    assert z.shape == (480, 640) and z.dtype == np.float32
    for v, u in [(0, 0), (0, 639), (479, 0), (479, 639), (238, 320)]:
        assert z[v, u] == pytest.approx(HEIGHT, abs=1e-4)
    cam.close()


def test_tilted_camera_depth_is_along_the_optical_axis() -> None:
    model, data = _model()
    tilt = 0.3
    data.mocap_quat[0] = (np.cos(tilt / 2), np.sin(tilt / 2), 0, 0)  # pitch about world x
    intr = d435_640x480()
    cam = SimulatedD435(model, data, intrinsics=intr)
    z = cam.true_depth().astype(float)
    # optical y = (0, -cos t, -sin t), z = (0, sin t, -cos t) in the world: the ray through row v
    # (y_n = (v - ppy)/fy) meets the floor at Z = H / (cos t + y_n sin t), the same in every column
    yn = (np.arange(480) - intr.ppy) / intr.fy
    expected = HEIGHT / (np.cos(tilt) + np.sin(tilt) * yn)
    assert np.abs(z[:, 320] - expected).max() < 2e-4
    assert np.abs(z[:, 5] - expected).max() < 2e-4
    cam.close()


def test_pinhole_matches_the_intrinsics_to_a_fraction_of_a_pixel() -> None:
    intr = Intrinsics(width=640, height=480, fx=384.0, fy=390.0, ppx=325.0, ppy=236.0)
    centre = (0.05, 0.03, 0.10)
    model, data = _model(disc=centre)
    cam = SimulatedD435(model, data, intrinsics=intr)
    z = cam.true_depth()
    v, u = np.nonzero((z > 0) & (z < HEIGHT - 0.05))
    # disc centre in the optical frame: x right = +x world, y down = -y world, Z = H - z
    p_cam = np.array([[centre[0], -centre[1], HEIGHT - centre[2] - 0.0005]])
    expected = intr.project(p_cam)[0]
    assert u.mean() == pytest.approx(expected[0], abs=0.3)
    assert v.mean() == pytest.approx(expected[1], abs=0.3)
    cam.close()


def test_noise_rms_at_400_mm_follows_the_formula() -> None:
    rng = np.random.default_rng(1)
    fine = d435_640x480().model_copy(update={"depth_scale": 0.0001})
    model = D435ErrorModel(dropout=0.0, stereo_shadow=False)
    z = np.full((480, 640), 0.4)
    measured = model.apply(z, fine, rng).astype(float) * fine.depth_scale
    expected = model.rms(0.4, fine.fx)
    assert expected == pytest.approx(0.4**2 * 0.08 / (384 * 0.05))
    rms = np.sqrt(np.mean((measured - 0.4) ** 2))
    assert rms == pytest.approx(expected, rel=0.1)
    # with 1 mm units the quantisation adds ~0.29 mm in quadrature, still within 20 %
    mm = model.apply(z, d435_640x480(), rng).astype(float) * 0.001
    assert np.sqrt(np.mean((mm - 0.4) ** 2)) == pytest.approx(expected, rel=0.2)
    # twice as far: four times the error
    far = model.apply(np.full((480, 640), 0.8), fine, rng).astype(float) * fine.depth_scale
    assert np.sqrt(np.mean((far - 0.8) ** 2)) == pytest.approx(4 * expected, rel=0.1)


def test_quantisation_to_one_millimetre() -> None:
    out = _exact().apply(
        np.array([[0.4004, 0.4006, 0.25, 1.0]]), d435_640x480(), np.random.default_rng(0)
    )
    assert out.dtype == np.uint16
    assert out.tolist() == [[400, 401, 250, 1000]]


def test_nothing_nearer_than_min_z() -> None:
    model = _exact()
    min_z = model.min_z(384.0)
    assert min_z == pytest.approx(0.1524, abs=1e-3)
    out = model.apply(
        np.array([[0.10, min_z - 0.002, min_z + 0.002, 0.0]]),
        d435_640x480(),
        np.random.default_rng(0),
    )
    assert out.tolist()[0][:2] == [0, 0]
    assert out[0, 2] > 0 and out[0, 3] == 0


def test_dropouts_happen_at_the_given_rate_and_are_seeded() -> None:
    model = D435ErrorModel(dropout=0.05, stereo_shadow=False)
    z = np.full((480, 640), 0.4)
    a = model.apply(z, d435_640x480(), np.random.default_rng(3))
    b = model.apply(z, d435_640x480(), np.random.default_rng(3))
    c = model.apply(z, d435_640x480(), np.random.default_rng(4))
    assert np.mean(a == 0) == pytest.approx(0.05, abs=0.005)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_stereo_shadow_band_lies_left_of_a_raised_block() -> None:
    model, data = _model(block=True)
    intr = d435_640x480()
    cam = SimulatedD435(
        model, data, error=D435ErrorModel(subpixel=0.0, dropout=0.0), intrinsics=intr
    )
    z = cam.true_depth()
    raw = cam.error.apply(z, intr, cam.rng)
    row = 238
    top = np.nonzero(np.abs(z[row] - (HEIGHT - BLOCK_TOP)) < 1e-3)[0]
    left_edge, right_edge = top.min(), top.max()
    fb = intr.fx * 0.05
    band = fb / (HEIGHT - BLOCK_TOP) - fb / HEIGHT  # disparity jump at the block's edge (px)
    shadow = np.nonzero(raw[row, :left_edge] == 0)[0]
    # floor just left of the block is shadowed over ~band pixels; the block itself reads
    floor_left = shadow[shadow > 100]
    assert abs(len(floor_left) - band) <= 2.0
    assert floor_left.max() == left_edge - 1
    assert np.all(raw[row, left_edge : right_edge + 1] > 0)
    # right of the block, nothing is shadowed
    assert np.all(raw[row, right_edge + 1 : 630] > 0)
    # the right imager does not see the leftmost fx*B/Z columns: the D435's left band
    left_band = fb / HEIGHT
    assert np.all(raw[row, : int(left_band) - 1] == 0)
    assert np.all(raw[row, int(left_band) + 1 : 100] > 0)
    cam.close()


def test_frames_arrive_as_librealsense_depth_frames() -> None:
    model, data = _model()
    cam = SimulatedD435(model, data, seed=5)
    with cam:
        frame = cam.read()
        assert isinstance(frame, rs.depth_frame)
        assert (frame.get_width(), frame.get_height()) == (640, 480)
        assert frame.get_distance(400, 238) == pytest.approx(HEIGHT, abs=0.005)
        raw = np.asanyarray(frame.get_data())
        assert raw.dtype == np.uint16
        # zeros: the left band (fx*B/Z = 48 of 640 columns) plus 0.2 % dropouts
        assert 0.07 < np.mean(raw == 0) < 0.085
    cam.close()


def test_missing_camera_or_site_is_a_camera_error() -> None:
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><site name="s"/></worldbody></mujoco>'
    )
    data = mujoco.MjData(model)
    with pytest.raises(CameraError, match="camera_optical"):
        SimulatedD435(model, data)
    with pytest.raises(CameraError, match="d435"):
        DepthRenderer(model, data, d435_640x480())


def test_hold_at_fixes_the_camera_pose() -> None:
    model, data = _model()
    cam = SimulatedD435(model, data, error=_exact())
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[2, 3] = 0.25
    cam.hold_at(T)
    assert np.allclose(cam.T_world_camera(), T)
    assert cam.true_depth()[238, 320] == pytest.approx(0.25, abs=1e-4)
    cam.hold_at(None)
    assert cam.true_depth()[238, 320] == pytest.approx(HEIGHT, abs=1e-4)
    cam.close()
