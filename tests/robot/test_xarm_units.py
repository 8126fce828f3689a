"""SI ⇄ SDK unit conversions of the xArm driver."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from covillm.geometry.transforms import T_from_xyz_rpy
from covillm.robot.xarm.units import T_from_sdk_pose, metres, mm, sdk_pose_from_T


def test_zero_pose_of_the_xarm6() -> None:
    # REFERENCE.md: at all-zero joints the SDK reports (207, 0, 112) mm, roll 180°, pitch 0, yaw 0
    T = T_from_sdk_pose([207.0, 0.0, 112.0, 180.0, 0.0, 0.0])
    assert np.allclose(T[:3, 3], [0.207, 0.0, 0.112])
    assert np.allclose(T[:3, :3], np.diag([1.0, -1.0, -1.0]))


def test_scalar_conversions() -> None:
    assert mm(0.4) == pytest.approx(400.0)
    assert metres(84) == pytest.approx(0.084)
    assert metres(mm(0.1234)) == pytest.approx(0.1234)


angles = st.floats(-math.pi + 1e-3, math.pi - 1e-3)
positions = st.floats(-0.8, 0.8)


@given(
    st.tuples(positions, positions, positions),
    st.tuples(angles, st.floats(-1.5, 1.5), angles),
)
def test_pose_round_trip(xyz: tuple[float, float, float], rpy: tuple[float, float, float]) -> None:
    T = T_from_xyz_rpy(xyz, rpy)
    pose = sdk_pose_from_T(T)
    assert pose[:3] == pytest.approx([v * 1000 for v in xyz], abs=1e-9)
    assert pose[3:] == pytest.approx([math.degrees(a) for a in rpy], abs=1e-6)
    assert np.allclose(T_from_sdk_pose(pose), T, atol=1e-12)


def test_short_pose_is_rejected() -> None:
    with pytest.raises(ValueError, match="6 values"):
        T_from_sdk_pose([1.0, 2.0, 3.0])
