"""The twin's arm behind the :class:`~covillm.robot.base.Robot` interface.

``move_to(T_base_flange*)`` first checks the target against the safety box of the config (flange
inside ``workspace_min … workspace_max``, flange and fingertips above ``surface_z``) and solves
IK from the current joints; a pose that fails either check raises
:class:`~covillm.robot.base.WorkspaceError` and the arm does not move. Otherwise the flange follows
the straight line to the target (position linear, orientation along the geodesic) with min-jerk
timing s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/T, where T is the longest of distance / speed,
angle / 1 rad·s⁻¹ and the largest joint step / 180°·s⁻¹ (× 1.875, the min-jerk peak ratio), with
speed capped at ``robot.speed_max``. Each 10 ms the waypoint is solved by IK (warm start) and sent
to the joint position servos; between waypoints MuJoCo steps the full physics (gravity-
compensated links, contacts, the gripped part). If a waypoint has no IK solution the move falls
back to joint-space interpolation between the two IK solutions. After the path the arm settles
until the flange is within 20 µm of the target or 1 s passes.

``step_count`` and ``sim_time`` count every physics step, ``wall_time`` the seconds spent
stepping: the benchmark's real-time factor is ``sim_time / wall_time``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import mujoco
import numpy as np
from numpy.typing import NDArray

from covillm.config import CellConfig
from covillm.geometry.transforms import as_T, make_T
from covillm.robot.base import Robot, RobotError, WorkspaceError
from covillm.twin import xarm6
from covillm.twin.grasp import Grasper
from covillm.twin.ik import ArmIK, rotation_error
from covillm.twin.scene import TwinScene

CONTROL_DT = 0.01  # s between IK waypoints
SETTLE_TOL = 2e-5  # m
SETTLE_MAX_S = 1.0
GRIPPER_SPEED = 0.08  # m/s of opening change
ANGULAR_SPEED = 1.0  # rad/s of the flange


def min_jerk(tau: float) -> float:
    tau = min(max(tau, 0.0), 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


class TwinArm(Robot):
    """xArm 6 + G2 in a :class:`TwinScene`; ``weld_grasp=False`` holds parts by friction only."""

    def __init__(self, scene: TwinScene, config: CellConfig | None = None,
                 weld_grasp: bool = True) -> None:
        self.scene = scene
        self.config = config or scene.config
        m = scene.model
        self.ik = ArmIK(m)
        self.qadr = self.ik.qadr
        self.act = np.array([m.actuator(f"act{i + 1}").id for i in range(6)])
        self.finger_act = np.array([m.actuator(f"finger_{s}").id for s in ("left", "right")])
        self.finger_qadr = np.array([m.joint(f"{s}_finger_joint").qposadr[0]
                                     for s in ("left", "right")])
        self.finger_dadr = np.array([m.joint(f"{s}_finger_joint").dofadr[0]
                                     for s in ("left", "right")])
        self.flange = int(m.body("flange").id)
        self.grasper = Grasper(scene, weld=weld_grasp)
        self.connected = False
        self.stopped = False
        self.on_tick: list[Callable[[], None]] = []
        """Called after every control tick of a motion (video recorders, live views)."""
        self.step_count = 0
        self.wall_time = 0.0

    # ------------------------------------------------------------------ state
    @property
    def sim_time(self) -> float:
        return float(self.scene.data.time)

    @property
    def q(self) -> NDArray[np.float64]:
        return np.array(self.scene.data.qpos[self.qadr])

    def _require(self) -> None:
        if not self.connected:
            raise RobotError("twin arm is not connected (call connect())")

    def connect(self) -> None:
        self.connected = True
        self.stopped = False

    def disconnect(self) -> None:
        self.connected = False

    def flange_pose(self) -> NDArray[np.float64]:
        d = self.scene.data
        return make_T(d.xmat[self.flange].reshape(3, 3), d.xpos[self.flange])

    def gripper_width(self) -> float:
        return float(self.scene.data.qpos[self.finger_qadr].sum())

    def stop(self) -> None:
        """Hold the current joint angles; later commands are refused until connect(). Safe to
        call from another thread: a motion in progress ends at its next control tick
        (:class:`RobotError`)."""
        self.scene.data.ctrl[self.act] = self.scene.data.qpos[self.qadr]
        self.stopped = True
        self.connected = False

    # ------------------------------------------------------------------ physics
    def step(self, n: int = 1) -> None:
        t0 = time.perf_counter()
        m, d = self.scene.model, self.scene.data
        for _ in range(n):
            mujoco.mj_step(m, d)
        self.step_count += n
        self.wall_time += time.perf_counter() - t0

    def wait(self, seconds: float) -> None:
        """Let the physics run with the current commands."""
        self.step(max(1, round(seconds / self.scene.model.opt.timestep)))

    def _raise_if_stopped(self) -> None:
        if self.stopped:
            raise RobotError("the twin arm was stopped (stop()) during a motion")

    def _tick(self, n: int) -> None:
        """One control tick of a motion (``n`` physics steps), unless stop() came first."""
        self._raise_if_stopped()
        self.step(n)
        for hook in self.on_tick:
            hook()

    def _steps_per_tick(self) -> int:
        return max(1, round(CONTROL_DT / self.scene.model.opt.timestep))

    # ------------------------------------------------------------------ motion
    def check_pose(self, T_base_flange: NDArray[np.float64]) -> NDArray[np.float64]:
        """Validate a target; returns its IK solution or raises :class:`WorkspaceError`."""
        try:
            T = as_T(T_base_flange, "T_base_flange")
        except ValueError as exc:
            raise WorkspaceError(str(exc)) from exc
        r = self.config.robot
        p = T[:3, 3]
        lo, hi = np.array(r.workspace_min), np.array(r.workspace_max)
        if np.any(p < lo) or np.any(p > hi):
            raise WorkspaceError(
                f"flange target {np.round(p, 4).tolist()} m is outside the workspace box "
                f"{list(r.workspace_min)} … {list(r.workspace_max)}"
            )
        tip = p + T[:3, 2] * r.gripper_length
        if min(p[2], tip[2]) < r.surface_z:
            raise WorkspaceError(
                f"target puts the gripper below the surface (fingertips at z = {tip[2]:.4f} m, "
                f"surface at {r.surface_z} m)"
            )
        sol = self.ik.solve(T, self.q)
        if not sol.success:
            raise WorkspaceError(
                f"flange target {np.round(p, 4).tolist()} m is unreachable "
                f"(IK error {sol.pos_err * 1000:.1f} mm, {np.degrees(sol.rot_err):.1f}°)"
            )
        return sol.q

    def move_to(self, T_base_flange: NDArray[np.float64], speed: float | None = None) -> None:
        self._require()
        q_goal = self.check_pose(T_base_flange)
        T_goal = np.asarray(T_base_flange, dtype=float)
        cap = self.config.robot.speed_max
        v = cap if speed is None else min(speed, cap)
        if v <= 0:
            raise RobotError(f"speed must be positive, got {speed}")
        T0 = self.flange_pose()
        q0 = self.q
        dist = float(np.linalg.norm(T_goal[:3, 3] - T0[:3, 3]))
        omega = rotation_error(T_goal[:3, :3], T0[:3, :3])
        angle = float(np.linalg.norm(omega))
        dq = float(np.max(np.abs(q_goal - q0)))
        duration = 1.875 * max(dist / v, angle / ANGULAR_SPEED, dq / xarm6.JOINT_SPEED_MAX)
        duration = max(duration, 2 * CONTROL_DT)
        ticks = int(np.ceil(duration / CONTROL_DT))
        n = self._steps_per_tick()
        # Cartesian waypoints by IK; fall back to joint interpolation if one fails.
        path: list[NDArray[np.float64]] = []
        q = q0
        for k in range(1, ticks + 1):
            s = min_jerk(k / ticks)
            R = _rotate(T0[:3, :3], omega * s)
            T = make_T(R, T0[:3, 3] + s * (T_goal[:3, 3] - T0[:3, 3]))
            sol = self.ik.solve_from(T, q, max_iter=30)
            if not sol.success or np.max(np.abs(sol.q - q)) > 0.2:
                path = [q0 + min_jerk(j / ticks) * (q_goal - q0) for j in range(1, ticks + 1)]
                break
            q = sol.q
            path.append(q)
        d = self.scene.data
        for qk in path:
            self._raise_if_stopped()
            d.ctrl[self.act] = qk
            self._tick(n)
        self._raise_if_stopped()
        d.ctrl[self.act] = q_goal
        settle = 0
        while settle < SETTLE_MAX_S / CONTROL_DT:
            self._tick(n)
            settle += 1
            if np.linalg.norm(self.flange_pose()[:3, 3] - T_goal[:3, 3]) < SETTLE_TOL:
                break

    def set_gripper(self, width: float) -> None:
        self._require()
        if not 0.0 <= width <= xarm6.GRIPPER_STROKE:
            raise RobotError(f"gripper width {width} m is outside 0 … {xarm6.GRIPPER_STROKE} m")
        current = self.gripper_width()
        if width > current:
            self.grasper.release()
        d = self.scene.data
        start = d.qpos[self.finger_qadr].copy()
        duration = max(abs(width - current) / GRIPPER_SPEED, 0.05)
        ticks = int(np.ceil(duration / CONTROL_DT))
        n = self._steps_per_tick()
        for k in range(1, ticks + 1):
            self._raise_if_stopped()
            d.ctrl[self.finger_act] = start + (k / ticks) * (width / 2 - start)
            self._tick(n)
        for _ in range(int(0.5 / CONTROL_DT)):  # fingers stop at the part or the target
            self._tick(n)
            if np.max(np.abs(d.qvel[self.finger_dadr])) < 1e-3:
                break
        if width < current:
            self.grasper.try_attach()
            self.wait(0.05)

    @property
    def held_part(self) -> str | None:
        return self.grasper.held


def _rotate(R0: NDArray[np.float64], omega: NDArray[np.float64]) -> NDArray[np.float64]:
    """exp([ω]×) · R0."""
    quat = np.zeros(4)
    mujoco.mju_axisAngle2Quat(quat, omega / (np.linalg.norm(omega) or 1.0),
                              float(np.linalg.norm(omega)))
    Rw = np.zeros(9)
    mujoco.mju_quat2Mat(Rw, quat)
    return Rw.reshape(3, 3) @ R0
