"""Colour in recordings: rs.recorder writes depth + RGB8 with their extrinsics; playback gives the
raw colour bit-exactly and the colour aligned to depth by rs.align, as the live backend does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from covillm.camera.base import CameraError, ColourFrame
from covillm.camera.recording import RecordingCamera, RecordingWriter, record
from covillm.camera.software import SoftwareDepthCamera
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import invert, make_T, rotation_from_rpy

DEPTH = Intrinsics(width=96, height=72, fx=70.0, fy=70.0, ppx=47.5, ppy=35.5, depth_scale=0.001)
COLOUR = Intrinsics(width=160, height=120, fx=130.0, fy=130.0, ppx=79.5, ppy=59.5)
T_DEPTH_COLOUR = make_T(rotation_from_rpy(0.0, 0.02, 0.01), [0.05, 0.001, -0.002])


def depth_image() -> np.ndarray:
    """Left half 500 mm, right half 400 mm: alignment must use each pixel's own depth."""
    d = np.full((DEPTH.height, DEPTH.width), 500, np.uint16)
    d[:, DEPTH.width // 2:] = 400
    return d


def colour_image(n: int) -> np.ndarray:
    """Each colour pixel names itself: R = column, G = row (both < 256), B = frame number."""
    v, u = np.mgrid[0:COLOUR.height, 0:COLOUR.width]
    return np.stack([u, v, np.full_like(u, n)], axis=2).astype(np.uint8)


def colour_pixel(depth: np.ndarray, du: float = 0.0,
                 dv: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Where the point of depth pixel ``(u + du, v + dv)`` lands in the colour image (pinhole):
    p_d = Z·K_d⁻¹[u, v, 1], p_c = T_colour_depth · p_d, (u_c, v_c) = K_c p_c / z_c."""
    v, u = np.mgrid[0:DEPTH.height, 0:DEPTH.width].astype(float)
    u, v = u + du, v + dv
    z = depth * DEPTH.depth_scale
    p = np.stack([(u - DEPTH.ppx) / DEPTH.fx * z, (v - DEPTH.ppy) / DEPTH.fy * z, z], axis=-1)
    T = invert(T_DEPTH_COLOUR)
    q = p @ T[:3, :3].T + T[:3, 3]
    return (COLOUR.fx * q[..., 0] / q[..., 2] + COLOUR.ppx,
            COLOUR.fy * q[..., 1] / q[..., 2] + COLOUR.ppy)


def inside_footprint(got_u: np.ndarray, got_v: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """rs.align's contract: a depth pixel takes a colour pixel inside the projection of its own
    square (corners u ± 0.5, v ± 0.5), the rounding of the corners allowed."""
    u0, v0 = colour_pixel(depth, -0.5, -0.5)
    u1, v1 = colour_pixel(depth, 0.5, 0.5)
    return ((got_u >= np.minimum(u0, u1) - 0.5) & (got_u <= np.maximum(u0, u1) + 0.5)
            & (got_v >= np.minimum(v0, v1) - 0.5) & (got_v <= np.maximum(v0, v1) + 0.5))


def write_recording(path: Path, n: int = 4) -> None:
    with RecordingWriter(path, DEPTH, colour_intrinsics=COLOUR,
                         T_depth_colour=T_DEPTH_COLOUR) as writer:
        for k in range(1, n + 1):
            writer.write(depth_image(), colour=colour_image(k))
        assert writer.frames_written == n


def test_colour_recording_plays_back_raw_and_aligned(tmp_path: Path) -> None:
    path = tmp_path / "rgbd.db3"
    write_recording(path)
    with RecordingCamera(path) as cam:
        assert cam.has_colour
        assert cam.colour_intrinsics is not None
        assert cam.colour_intrinsics.model_dump(exclude={"depth_scale"}) == COLOUR.model_dump(
            exclude={"depth_scale"})
        for k in range(1, 5):
            depth = cam.read()
            assert np.array_equal(np.asanyarray(depth.get_data()), depth_image())
            raw = cam.read_colour()
            assert isinstance(raw, ColourFrame)
            assert np.array_equal(raw.image, colour_image(k))  # raw colour: bit-exact
            np.testing.assert_allclose(raw.T_depth_colour, T_DEPTH_COLOUR, atol=1e-6)
            aligned = cam.read_colour(aligned=True)
            assert aligned is not None
            assert aligned.image.shape == (DEPTH.height, DEPTH.width, 3)
            assert aligned.intrinsics == cam.intrinsics == DEPTH
            assert np.array_equal(aligned.T_depth_colour, np.eye(4))
            # depth pixels outside the (narrower) colour view stay black; the rest hold the
            # colour of this very frame
            seen = aligned.image[..., 2] > 0
            assert 0.6 < seen.mean() < 1.0
            assert (aligned.image[..., 2][seen] == k).all()
        with pytest.raises(CameraError, match="ended after 4 frames"):
            cam.read()
    # every aligned pixel holds a colour pixel its own square projects onto, with its own
    # depth; the depth step is kept 3 px clear of (occlusion there is rs.align's business)
    got_u = aligned.image[..., 0].astype(float)
    got_v = aligned.image[..., 1].astype(float)
    inner = np.zeros(seen.shape, bool)
    inner[2:-2, 2:DEPTH.width // 2 - 3] = True
    inner[2:-2, DEPTH.width // 2 + 3:-2] = True
    inner &= seen
    assert inner.sum() > 2500
    assert inside_footprint(got_u, got_v, depth_image())[inner].all()
    # the check is sharp: taking the near half at the far half's depth (500 mm, 3 px apart at
    # this 50 mm baseline) puts its pixels outside their footprints
    wrong = inside_footprint(got_u, got_v, np.full_like(depth_image(), 500))
    near = inner.copy()
    near[:, : DEPTH.width // 2] = False
    assert not wrong[near].any()


def test_recording_without_colour_gives_none(tmp_path: Path) -> None:
    path = tmp_path / "depth.db3"
    with RecordingWriter(path, DEPTH) as writer:
        writer.write(depth_image())
        with pytest.raises(CameraError, match="has no colour stream"):
            writer.write(depth_image(), colour=colour_image(1))
    with RecordingCamera(path) as cam:
        assert not cam.has_colour
        assert cam.colour_intrinsics is None
        cam.read()
        assert cam.read_colour() is None
        assert cam.read_colour(aligned=True) is None


def test_writer_rejects_bad_colour(tmp_path: Path) -> None:
    with RecordingWriter(tmp_path / "x.db3", DEPTH, colour_intrinsics=COLOUR,
                         T_depth_colour=T_DEPTH_COLOUR) as writer:
        with pytest.raises(CameraError, match="160x120"):
            writer.write(depth_image(), colour=np.zeros((120, 150, 3), np.uint8))
        with pytest.raises(CameraError, match="HxWx3 uint8"):
            writer.write(depth_image(), colour=np.zeros((120, 160), np.uint8))
        aligned = ColourFrame(np.zeros((72, 96, 3), np.uint8), DEPTH)
        with pytest.raises(CameraError, match="not one aligned to depth"):
            writer.write(depth_image(), colour=aligned)
        assert writer.frames_written == 0
    with pytest.raises(CameraError, match="rigid transform"):
        RecordingWriter(tmp_path / "y.db3", DEPTH, colour_intrinsics=COLOUR,
                        T_depth_colour=np.diag([2.0, 1.0, 1.0, 1.0]))


class _ColourCamera(SoftwareDepthCamera):
    """A software depth camera with a colour stream: frame n's colour is ``colour_image(n)``."""

    def read_colour(self, aligned: bool = False) -> ColourFrame | None:
        assert not aligned
        return ColourFrame(colour_image(self.frames_read), COLOUR, T_DEPTH_COLOUR)


def test_record_keeps_a_cameras_colour(tmp_path: Path) -> None:
    path = tmp_path / "recorded.db3"
    with _ColourCamera(DEPTH, [depth_image()] * 3) as cam:
        record(cam, path, 3)
    with RecordingCamera(path) as playback:
        for k in range(1, 4):
            playback.read()
            frame = playback.read_colour()
            assert frame is not None and np.array_equal(frame.image, colour_image(k))
    with _ColourCamera(DEPTH, [depth_image()] * 2) as cam:
        record(cam, tmp_path / "depth_only.db3", 2, colour=False)
    with RecordingCamera(tmp_path / "depth_only.db3") as playback:
        assert not playback.has_colour
