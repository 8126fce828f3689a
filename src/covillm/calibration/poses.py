"""A plan of flange poses for hand-eye calibration: large rotations, small translations.

Each pose puts the camera on a sphere cap around the board's centre ``c`` and looks at it:
the camera sits at ``c + d · u`` with ``u`` tilted ``θ`` from the board's normal toward azimuth
``φ``, its optical axis is ``−u``, and it is turned ``ψ`` about that axis from the heading a
top-down view has. Then ``T_base_flange = T_base_camera · X₀⁻¹`` with ``X₀`` the nominal
``T_flange_camera``. The first pose looks straight down; the others take azimuths on the golden
angle (``φ_k = k · 137.5°``, evenly spread for any count), tilts ``θ`` from ``min_tilt`` to
``max_tilt`` and turns ``ψ`` alternating in sign up to ``max_turn``, with distances drawn in
``distance ± 0.04 m`` from the seed. So consecutive poses differ by rotations about all three
axes, as the hand-eye literature advises, while the translations stay within a few centimetres.

Poses whose flange leaves the workspace box, or whose fingertips go below the surface, are
dropped; ``reachable`` (e.g. an arm's IK check) drops more. The plan draws more candidates than
asked so that ``n`` survive where possible.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from covillm.calibration.errors import TooFewPosesError
from covillm.config import CellConfig
from covillm.geometry.transforms import invert, make_T, rotation_from_rpy

GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


def look_at(center: NDArray[np.float64], eye: NDArray[np.float64],
            heading: NDArray[np.float64], turn: float) -> NDArray[np.float64]:
    """``T_base_camera`` at ``eye`` with +z toward ``center`` and +x near ``heading``, then
    turned by ``turn`` (rad) about the optical axis."""
    z = center - eye
    z /= np.linalg.norm(z)
    x = heading - z * (heading @ z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z]) @ rotation_from_rpy(0.0, 0.0, turn)
    return make_T(R, eye)


def in_box(T_base_flange: NDArray[np.float64], config: CellConfig) -> bool:
    """Flange inside the workspace box and fingertips above the surface."""
    r = config.robot
    p = T_base_flange[:3, 3]
    if np.any(p < np.array(r.workspace_min)) or np.any(p > np.array(r.workspace_max)):
        return False
    tip = p + T_base_flange[:3, 2] * r.gripper_length
    return bool(min(p[2], tip[2]) > r.surface_z + 0.02)


def plan_poses(
    T_base_board_center: NDArray[np.float64],
    config: CellConfig,
    n: int = 15,
    seed: int = 0,
    distance: float = 0.36,
    min_tilt_deg: float = 12.0,
    max_tilt_deg: float = 30.0,
    max_turn_deg: float = 30.0,
    reachable: Callable[[NDArray[np.float64]], bool] | None = None,
) -> list[NDArray[np.float64]]:
    """``n`` flange poses around a board whose centre frame (z out of the board, toward the
    camera) is ``T_base_board_center`` (see the module docstring)."""
    if n < 1:
        raise TooFewPosesError(f"a pose plan needs at least 1 pose, got {n}")
    rng = np.random.default_rng(seed)
    X0_inv = invert(config.extrinsic.T_flange_camera)
    c = T_base_board_center[:3, 3]
    normal = T_base_board_center[:3, 2]
    # Heading of the image x axis in a top-down scan (as skills.scan_pose keeps it).
    R_down = rotation_from_rpy(np.pi, 0.0, 0.0) @ config.extrinsic.T_flange_camera[:3, :3]
    heading = R_down[:, 0]
    e1 = heading - normal * (heading @ normal)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    out: list[NDArray[np.float64]] = []
    for k in range(4 * n + 8):
        if len(out) == n:
            break
        if k == 0:
            theta, phi, turn = 0.0, 0.0, 0.0
        else:
            frac = ((k - 1) % 5) / 4.0
            theta = np.radians(min_tilt_deg + frac * (max_tilt_deg - min_tilt_deg))
            phi = k * GOLDEN_ANGLE
            turn = np.radians(max_turn_deg) * (1 if k % 2 else -1) * (0.5 + 0.5 * ((k // 2) % 2))
        d = distance + rng.uniform(-0.04, 0.04)
        u = np.cos(theta) * normal + np.sin(theta) * (np.cos(phi) * e1 + np.sin(phi) * e2)
        T_bc = look_at(c, c + d * u, heading, turn)
        T_bf = T_bc @ X0_inv
        if not in_box(T_bf, config):
            continue
        if reachable is not None and not reachable(T_bf):
            continue
        out.append(T_bf)
    return out
