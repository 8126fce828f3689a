import numpy as np
import pytest

from covillm.geometry.transforms import (
    T_from_xyz_rpy,
    as_T,
    invert,
    make_T,
    rotation_from_rpy,
    rpy_from_rotation,
    transform_point,
    xyz_rpy_from_T,
)


def test_rpy_round_trip_random() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        rpy = rng.uniform([-np.pi, -np.pi / 2 + 1e-3, -np.pi], [np.pi, np.pi / 2 - 1e-3, np.pi])
        R = rotation_from_rpy(*rpy)
        assert np.allclose(R @ R.T, np.eye(3))
        assert np.allclose(rotation_from_rpy(*rpy_from_rotation(R)), R, atol=1e-9)


def test_roll_180_points_z_down() -> None:
    # The xArm's zero pose reports roll 180°: the flange z axis points down in the base frame.
    R = rotation_from_rpy(np.pi, 0.0, 0.0)
    assert np.allclose(R @ [0, 0, 1], [0, 0, -1])


def test_rpy_gimbal_lock_still_reconstructs() -> None:
    R = rotation_from_rpy(0.3, np.pi / 2, -0.4)
    assert np.allclose(rotation_from_rpy(*rpy_from_rotation(R)), R, atol=1e-9)


def test_invert_and_compose() -> None:
    T_a_b = T_from_xyz_rpy([0.1, -0.2, 0.3], [0.2, -0.1, 1.0])
    T_b_c = T_from_xyz_rpy([0.0, 0.05, -0.02], [np.pi, 0.0, 0.3])
    T_a_c = T_a_b @ T_b_c
    p_c = np.array([0.01, 0.02, 0.4])
    assert np.allclose(
        transform_point(T_a_c, p_c), transform_point(T_a_b, transform_point(T_b_c, p_c))
    )
    assert np.allclose(invert(T_a_b) @ T_a_b, np.eye(4))
    xyz, rpy = xyz_rpy_from_T(T_a_b)
    assert np.allclose(T_from_xyz_rpy(xyz, rpy), T_a_b)


def test_transform_point_batch() -> None:
    T = make_T(rotation_from_rpy(0, 0, np.pi / 2), [1.0, 0, 0])
    pts = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    assert np.allclose(transform_point(T, pts), [[1.0, 1.0, 0], [0.0, 0.0, 0]])


@pytest.mark.parametrize(
    "bad, msg",
    [
        (np.eye(3), "4x4"),
        (np.full((4, 4), np.nan), "non-finite"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "rotation"),
        (np.vstack([np.eye(4)[:3], [1, 0, 0, 1]]), "last row"),
    ],
)
def test_as_T_rejects(bad: np.ndarray, msg: str) -> None:
    with pytest.raises(ValueError, match=msg):
        as_T(bad)


def test_the_quick_rigidity_test_passes_only_what_the_full_checks_pass() -> None:
    """``as_T`` decides the common case by ``is_clearly_rigid``: whatever passes it must pass
    the full NumPy checks, and what fails it still gets them (and their messages)."""
    from covillm.geometry.transforms import is_clearly_rigid

    def full_checks(T: np.ndarray) -> bool:
        R = T[:3, :3]
        return bool(
            np.all(np.isfinite(T))
            and np.allclose(T[3], [0, 0, 0, 1], atol=1e-9)
            and np.allclose(R @ R.T, np.eye(3), atol=1e-5)
            and np.linalg.det(R) > 0
        )

    rng = np.random.default_rng(0)
    quick = 0
    for _ in range(400):
        T = T_from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3))
        T[:3, :3] += rng.normal(0, 10 ** rng.uniform(-7, -4), (3, 3))
        if is_clearly_rigid(T):
            quick += 1
            assert full_checks(T)
    assert 0 < quick < 400
    nearly = np.eye(4)
    nearly[0, 1] = 7e-6  # inside as_T's tolerance (1e-5), outside the quick test's (5e-6)
    assert not is_clearly_rigid(nearly) and np.array_equal(as_T(nearly), nearly)
