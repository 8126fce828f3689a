"""SoftwareDepthCamera: numpy images in, real librealsense depth frames out."""

from __future__ import annotations

import itertools

import numpy as np
import pyrealsense2 as rs
import pytest

from covillm.camera.base import CameraError
from covillm.camera.software import (
    D435_BASELINE_M,
    SoftwareDepthCamera,
    SoftwareDepthDevice,
    intrinsics_from_rs,
    rs_intrinsics,
)
from covillm.geometry.intrinsics import Intrinsics, d435_640x480


def _small() -> Intrinsics:
    return Intrinsics(width=64, height=48, fx=40.0, fy=41.0, ppx=31.5, ppy=23.0)


def test_frames_arrive_bit_exact_with_growing_numbers() -> None:
    intr = _small()
    rng = np.random.default_rng(1)
    images = [rng.integers(0, 3000, (48, 64), dtype=np.uint16) for _ in range(4)]
    with SoftwareDepthCamera(intr, images, fps=30) as cam:
        numbers, stamps = [], []
        for image in images:
            frame = cam.read()
            assert isinstance(frame, rs.depth_frame)
            assert np.array_equal(np.asanyarray(frame.get_data()), image)
            numbers.append(frame.get_frame_number())
            stamps.append(frame.get_timestamp())
        assert numbers == [1, 2, 3, 4]
        assert np.allclose(np.diff(stamps), 1000.0 / 30)
        with pytest.raises(CameraError, match="ended after 4 frames"):
            cam.read()


def test_stream_carries_intrinsics_and_depth_units() -> None:
    intr = Intrinsics(
        width=64, height=48, fx=40.0, fy=41.0, ppx=31.5, ppy=23.0, depth_scale=0.0001,
        coeffs=(0.1, -0.02, 0.001, 0.0, 0.003),
    )
    with SoftwareDepthCamera(intr, itertools.repeat(np.ones((48, 64), np.uint16))) as cam:
        frame = cam.read()
        profile = frame.get_profile().as_video_stream_profile()
        got = intrinsics_from_rs(profile.get_intrinsics(), frame.get_units())
        assert profile.format() == rs.format.z16
        want = intr.model_dump()
        for key in ("width", "height", "fx", "fy", "ppx", "ppy", "depth_scale"):
            assert got.model_dump()[key] == pytest.approx(want[key], rel=1e-6)
        assert got.coeffs == pytest.approx(intr.coeffs, rel=1e-6)
        assert profile.get_intrinsics().model == rs.distortion.brown_conrady


def test_disparity_transform_really_acts() -> None:
    """disparity = fx · B · 32 / Z (1/32 px): 384 · 50 mm · 32 / 400 mm = 1536."""
    intr = d435_640x480()
    image = np.full((480, 640), 400, np.uint16)
    with SoftwareDepthCamera(intr, itertools.repeat(image)) as cam:
        frame = cam.read()
        disparity = rs.disparity_transform(True).process(frame)
        assert disparity.get_profile().format() == rs.format.disparity32
        values = np.asanyarray(disparity.get_data()).view(np.float32)
        expected = intr.fx * D435_BASELINE_M * 1000 * 32 / 400
        assert values[240, 320] == pytest.approx(expected, rel=1e-5)
        back = rs.disparity_transform(False).process(disparity)
        assert np.array_equal(np.asanyarray(back.get_data()), image)


def test_without_baseline_option_the_sdk_passes_frames_through() -> None:
    """Why the software device adds ``stereo_baseline``: the SDK behaviour we rely on."""
    intr = _small()
    device = rs.software_device()
    sensor = device.add_sensor("Depth")
    stream = rs.video_stream()
    stream.type, stream.index, stream.uid = rs.stream.depth, 0, 0
    stream.width, stream.height, stream.fps, stream.bpp = 64, 48, 30, 2
    stream.fmt, stream.intrinsics = rs.format.z16, rs_intrinsics(intr)
    profile = sensor.add_video_stream(stream, True).as_video_stream_profile()
    queue = rs.frame_queue(2, keep_frames=True)
    sensor.open(profile)
    sensor.start(queue)
    frame = rs.software_video_frame()
    frame.pixels = np.full((48, 64), 400, np.uint16)
    frame.bpp, frame.stride, frame.timestamp, frame.frame_number = 2, 128, 0.0, 1
    frame.domain, frame.profile = rs.timestamp_domain.hardware_clock, profile
    sensor.on_video_frame(frame)
    out = rs.disparity_transform(True).process(queue.wait_for_frame(1000))
    assert out.get_profile().format() == rs.format.z16
    sensor.stop()
    sensor.close()


def test_callable_source_and_restart() -> None:
    intr = _small()
    calls = iter(range(100))

    def source() -> np.ndarray:
        return np.full((48, 64), 100 + next(calls), np.uint16)

    cam = SoftwareDepthCamera(intr, source)
    cam.start()
    assert np.asanyarray(cam.read().get_data())[0, 0] == 100
    cam.stop()
    cam.stop()
    cam.start()
    frame = cam.read()
    assert np.asanyarray(frame.get_data())[0, 0] == 101
    assert frame.get_frame_number() == 1
    cam.stop()


@pytest.mark.parametrize(
    ("image", "message"),
    [
        (np.zeros((48, 64), np.float32), r"\(uint16\), got float32"),
        (np.zeros((48, 64), np.uint8), r"\(uint16\), got uint8"),
        (np.zeros((48, 64, 3), np.uint16), r"single-channel HxW image, got shape \(48, 64, 3\)"),
        (np.zeros((24, 32), np.uint16), "is 32x24 but the intrinsics say 64x48"),
        ([[1, 2], [3, 4]], "numpy array, got list"),
    ],
)
def test_bad_frames_are_camera_errors(image: object, message: str) -> None:
    camera = SoftwareDepthCamera(_small(), itertools.repeat(image))  # type: ignore[arg-type]
    with camera as cam, pytest.raises(CameraError, match=message):
        cam.read()


def test_read_before_start_and_single_image_source() -> None:
    cam = SoftwareDepthCamera(_small(), [np.zeros((48, 64), np.uint16)])
    with pytest.raises(CameraError, match="not started"):
        cam.read()
    with pytest.raises(CameraError, match=r"itertools\.repeat"):
        SoftwareDepthCamera(_small(), np.zeros((48, 64), np.uint16)).start()


def test_device_rejects_nonpositive_baseline() -> None:
    with pytest.raises(CameraError, match="baseline"):
        SoftwareDepthDevice(_small(), baseline_m=0.0)
