"""Inverse kinematics of the twin's xArm 6: damped least squares on the MuJoCo model.

For a target ``T_base_flange*`` the error is the 6-vector e = [p* − p ; log(R* Rᵀ)] in the base
frame, and each iteration takes the Levenberg–Marquardt step

    Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e,     J = [J_p ; J_r] of the flange body,

clipped to a maximum norm and projected onto the joint limits. λ grows when the error does not
shrink (near singularities) and shrinks when it does. A pose counts as reached when the position
error is below ``tol_pos`` and the rotation error below ``tol_rot``; otherwise the solver retries
from a few seeds and reports failure, which the arm turns into a refusal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from covillm.twin.xarm6 import JOINT_LIMITS, JOINT_NAMES

SEEDS: tuple[tuple[float, ...], ...] = (
    (0.0, -0.601, -0.503, 0.0, 1.104, 0.0),
    (0.0, 0.2, -1.2, 0.0, 1.0, 0.0),
    (0.0, -0.9, -0.3, 0.0, 1.2, 0.0),
)


@dataclass(frozen=True)
class IKResult:
    q: NDArray[np.float64]
    success: bool
    pos_err: float
    rot_err: float
    iterations: int


def rotation_error(R_target: NDArray[np.float64], R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Axis-angle vector ω with exp([ω]×) R = R_target (base frame)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R_target @ R.T).reshape(9))
    omega = np.zeros(3)
    mujoco.mju_quat2Vel(omega, quat, 1.0)
    return omega


class ArmIK:
    """DLS solver bound to one model; keeps its own :class:`mujoco.MjData` scratch state."""

    def __init__(self, model: mujoco.MjModel, body: str = "flange") -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.body = model.body(body).id
        self.qadr = np.array([model.joint(n).qposadr[0] for n in JOINT_NAMES])
        self.dadr = np.array([model.joint(n).dofadr[0] for n in JOINT_NAMES])
        self.lo = np.array([lo for lo, _ in JOINT_LIMITS])
        self.hi = np.array([hi for _, hi in JOINT_LIMITS])
        self._jp = np.zeros((3, model.nv))
        self._jr = np.zeros((3, model.nv))

    def forward(self, q: Sequence[float] | NDArray[np.float64]) -> NDArray[np.float64]:
        """``T_base_flange`` of the model at joint angles ``q``."""
        self.data.qpos[self.qadr] = q
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)  # cdof, needed by the Jacobian
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[self.body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[self.body]
        return T

    def _error(self, T_target: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
        T = self.forward(q)
        return np.concatenate([T_target[:3, 3] - T[:3, 3], rotation_error(T_target[:3, :3],
                                                                          T[:3, :3])])

    def solve_from(self, T_target: NDArray[np.float64], q0: NDArray[np.float64],
                   tol_pos: float = 1e-5, tol_rot: float = 1e-4,
                   max_iter: int = 150, max_step: float = 0.3) -> IKResult:
        q = np.clip(np.asarray(q0, dtype=float), self.lo, self.hi)
        lam = 1e-3
        e = self._error(T_target, q)
        err = float(np.linalg.norm(e))
        it = 0
        for it in range(1, max_iter + 1):  # noqa: B007
            if np.linalg.norm(e[:3]) < tol_pos and np.linalg.norm(e[3:]) < tol_rot:
                break
            mujoco.mj_jacBody(self.model, self.data, self._jp, self._jr, self.body)
            J = np.vstack([self._jp[:, self.dadr], self._jr[:, self.dadr]])
            dq = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(6), e)
            n = np.linalg.norm(dq)
            if n > max_step:
                dq *= max_step / n
            q_new = np.clip(q + dq, self.lo, self.hi)
            e_new = self._error(T_target, q_new)
            err_new = float(np.linalg.norm(e_new))
            if err_new < err:
                q, e, err = q_new, e_new, err_new
                lam = max(lam * 0.5, 1e-6)
            else:
                lam = min(lam * 4.0, 1.0)
                self.forward(q)  # restore the scratch state for the next Jacobian
        pe, re = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        return IKResult(q=q, success=pe < tol_pos and re < tol_rot, pos_err=pe, rot_err=re,
                        iterations=it)

    def solve(self, T_target: NDArray[np.float64], q0: NDArray[np.float64],
              **kwargs: float) -> IKResult:
        """Solve from ``q0`` first (stays on its branch), then from the fixed seeds."""
        best = self.solve_from(T_target, q0, **kwargs)  # type: ignore[arg-type]
        if best.success:
            return best
        for seed in SEEDS:
            s = np.array(seed)
            s[0] = np.arctan2(T_target[1, 3], T_target[0, 3])
            res = self.solve_from(T_target, s, **kwargs)  # type: ignore[arg-type]
            if res.success:
                return res
            if res.pos_err < best.pos_err:
                best = res
        return best
