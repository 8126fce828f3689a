"""Recordings: rs.recorder writes .db3, rs.pipeline plays it back bit-exactly."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pyrealsense2 as rs
import pytest

from covillm.camera.base import CameraError
from covillm.camera.recording import RecordingCamera, RecordingWriter, record
from covillm.camera.software import SoftwareDepthCamera
from covillm.errors import InputError
from covillm.geometry.intrinsics import Intrinsics

INTR = Intrinsics(
    width=96, height=72, fx=57.3, fy=57.1, ppx=47.5, ppy=35.25, depth_scale=0.0001,
    coeffs=(0.01, -0.002, 0.0, 0.0, 0.0005),
)


def _images(n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    return [rng.integers(0, 65535, (72, 96), dtype=np.uint16) for _ in range(n)]


def test_record_then_play_back_bit_exact(tmp_path: Path) -> None:
    images = _images(12)
    path = tmp_path / "burst.db3"
    with SoftwareDepthCamera(INTR, images, baseline_m=0.055) as cam:
        assert record(cam, path, 12) == path
    assert path.stat().st_size > 12 * 96 * 72 * 2 * 0.5
    camera = RecordingCamera(path)
    with camera as playback:
        assert playback.intrinsics == INTR
        frames = [playback.read() for _ in images]
        for image, frame in zip(images, frames, strict=True):
            assert np.array_equal(np.asanyarray(frame.get_data()), image)
        assert [f.get_frame_number() for f in frames] == list(range(1, 13))
        assert frames[-1].get_timestamp() == pytest.approx(12 * 1000 / 30)
        sensor = rs.sensor.from_frame(frames[0])
        assert sensor.get_option(rs.option.stereo_baseline) == pytest.approx(55.0)
        # the disparity transform acts on played-back frames too (baseline was recorded)
        disparity = rs.disparity_transform(True).process(frames[0])
        assert disparity.get_profile().format() == rs.format.disparity32
        with pytest.raises(CameraError, match="ended after 12 frames"):
            playback.read()
    assert camera.frames_read == 12


def test_writer_takes_numpy_and_frames(tmp_path: Path) -> None:
    images = _images(3)
    path = tmp_path / "mixed.db3"
    with SoftwareDepthCamera(INTR, itertools.cycle(images)) as cam, RecordingWriter(
        path, INTR
    ) as writer:
        writer.write(images[0], timestamp_ms=5.0)
        writer.write(cam.read())
        writer.write(images[2])
        assert writer.frames_written == 3
        with pytest.raises(CameraError, match=r"recorded frame must be 16-bit depth \(uint16\)"):
            writer.write(images[0].astype(np.int32))
    with pytest.raises(CameraError, match="is closed"):
        writer.write(images[0])
    with RecordingCamera(path) as playback:
        got = [playback.read() for _ in range(3)]
    assert [f.get_timestamp() for f in got] == pytest.approx([5.0, 1000 / 30, 3000 / 30])
    for image, frame in zip([images[0], images[0], images[2]], got, strict=True):
        assert np.array_equal(np.asanyarray(frame.get_data()), image)


def test_slow_reader_loses_no_frame(tmp_path: Path) -> None:
    """Non-real-time playback waits for the reader instead of dropping frames."""
    images = [np.full((72, 96), i + 1, np.uint16) for i in range(40)]
    path = tmp_path / "slow.db3"
    with RecordingWriter(path, INTR) as writer:
        for image in images:
            writer.write(image)
    import time

    with RecordingCamera(path) as playback:
        time.sleep(0.3)
        values = []
        for _ in images:
            values.append(int(np.asanyarray(playback.read().get_data())[0, 0]))
            time.sleep(0.005)
    assert values == list(range(1, 41))


def test_bad_recording_paths(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="recording not found"):
        RecordingCamera(tmp_path / "none.db3").start()
    txt = tmp_path / "notes.txt"
    txt.write_text("x")
    with pytest.raises(InputError, match=r"must be a librealsense \.db3 or \.bag"):
        RecordingCamera(txt).start()
    junk = tmp_path / "junk.db3"
    junk.write_bytes(b"\0" * 100)
    with pytest.raises(InputError, match="cannot play recording"):
        RecordingCamera(junk).start()
    with pytest.raises(InputError, match=r"written as \.db3"):
        RecordingWriter(tmp_path / "out.bag", INTR)
    with pytest.raises(InputError, match="does not exist"):
        RecordingWriter(tmp_path / "no" / "out.db3", INTR)
    with pytest.raises(CameraError, match="not started"):
        RecordingCamera(junk).read()
