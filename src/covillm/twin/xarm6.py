"""The xArm 6 with a Gripper G2, built for MuJoCo from the official modified-DH parameters.

Modified (Craig) DH: the pose of link *i* in link *i−1* is

    T_{i−1,i}(q_i) = Rot_x(α_i) · Trans_x(a_i) · Rot_z(q_i + θ_i) · Trans_z(d_i)

with the table below (UFactory's kinematic parameters, metres and radians). Each MuJoCo link body
sits at ``Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d)`` in its parent, with its hinge on the local z
axis through the body origin; because ``Rot_z`` and ``Trans_z`` commute this is the same chain.
The last frame is the flange (the SDK's TCP frame with a zero TCP offset). At q = 0 it lies at
(0.207, 0, 0.112) m with roll π, pitch 0, yaw 0, which is what the controller reports.

Collision geometry is simple: one capsule per link segment. The gripper is a housing box and two
fingers on slide joints along the flange y axis, each driven by its own force-limited position
actuator to half the commanded opening (0…0.084 m), so a closing grip centres the part.
Gripper dimensions are a model of the G2 (housing and finger lengths are approximate).

Collision bits (contype / conaffinity): 1 environment, 2 parts, 4 arm links, 8 fingers; parts
collide with everything, fingers with parts and environment, links with parts only.
Geom groups: 2 arm and gripper, so a renderer can include or hide the robot.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray

# (d, alpha, a, theta_offset) per joint, metres / radians.
DH: tuple[tuple[float, float, float, float], ...] = (
    (0.267, 0.0, 0.0, 0.0),
    (0.0, -np.pi / 2, 0.0, -1.3849179),
    (0.0, 0.0, 0.28948866, 1.3849179),
    (0.3425, -np.pi / 2, 0.0775, 0.0),
    (0.0, np.pi / 2, 0.0, 0.0),
    (0.097, -np.pi / 2, 0.076, 0.0),
)
JOINT_LIMITS: tuple[tuple[float, float], ...] = (
    (-2 * np.pi, 2 * np.pi),
    (-2.0595, 2.0944),
    (-3.927, 0.19199),
    (-2 * np.pi, 2 * np.pi),
    (-1.693, np.pi),
    (-2 * np.pi, 2 * np.pi),
)
JOINT_SPEED_MAX = np.pi  # rad/s (180°/s)
JOINT_NAMES = tuple(f"joint{i}" for i in range(1, 7))

GRIPPER_STROKE = 0.084  # m, full opening
HOUSING_LENGTH = 0.110  # flange face → finger base (m), approximate G2 model
FINGER_LENGTH = 0.062  # finger base → fingertip (m)
GRIPPER_LENGTH = HOUSING_LENGTH + FINGER_LENGTH  # flange → fingertip along flange z
PAD_HEIGHT = 0.022  # contact pad height above the fingertip (m)
PAD_WIDTH = 0.020  # pad extent along flange x (m)
PAD_THICKNESS = 0.008  # pad extent along the closing axis (m)
FINGER_FORCE = 30.0  # N per finger, the grip force limit

LINK_MASS = (2.2, 2.0, 1.7, 1.3, 1.2, 0.3)
LINK_RADIUS = (0.050, 0.048, 0.045, 0.040, 0.038, 0.035)

ARM_CONTYPE, ARM_CONAFFINITY = 4, 2
FINGER_CONTYPE, FINGER_CONAFFINITY = 8, 3
ROBOT_GROUP = 2


def dh_link_transform(i: int, q: float) -> NDArray[np.float64]:
    """``T_{i−1,i}(q)`` for joint index ``i`` (0-based) from the modified-DH table."""
    d, alpha, a, theta0 = DH[i]
    ca, sa = np.cos(alpha), np.sin(alpha)
    ct, st = np.cos(q + theta0), np.sin(q + theta0)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def dh_forward_kinematics(q: Sequence[float] | NDArray[np.float64]) -> NDArray[np.float64]:
    """``T_base_flange`` = Π_i T_{i−1,i}(q_i), straight from the DH table (no MuJoCo)."""
    q = np.asarray(q, dtype=float).reshape(6)
    T = np.eye(4)
    for i in range(6):
        T = T @ dh_link_transform(i, float(q[i]))
    return T


def _quat(R: NDArray[np.float64]) -> NDArray[np.float64]:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).reshape(9))
    return quat


def _capsule(body: mujoco.MjsBody, p0: NDArray[np.float64], p1: NDArray[np.float64],
             radius: float, name: str) -> None:
    if np.linalg.norm(p1 - p0) < 1e-3:
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], pos=p0,
                      contype=ARM_CONTYPE, conaffinity=ARM_CONAFFINITY, group=ROBOT_GROUP,
                      mass=0.0, rgba=[0.85, 0.85, 0.88, 1])
        return
    body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, 0, 0],
                  fromto=np.concatenate([p0, p1]), contype=ARM_CONTYPE,
                  conaffinity=ARM_CONAFFINITY, group=ROBOT_GROUP, mass=0.0,
                  rgba=[0.85, 0.85, 0.88, 1])


def add_xarm6(spec: mujoco.MjSpec, parent: mujoco.MjsBody | None = None) -> None:
    """Add the arm (bodies ``link1``…``link6``, ``flange``), the G2 and their actuators to ``spec``.

    The base sits at the parent's origin. Actuators: ``act1``…``act6`` (joint position servos,
    gravity compensated links), ``finger_left`` / ``finger_right`` (finger position servos, metres
    of half-opening, force-limited to :data:`FINGER_FORCE`).
    """
    parent = parent if parent is not None else spec.worldbody
    base = parent.add_body(name="link_base")
    _capsule(base, np.array([0, 0, 0.04]), np.array([0, 0, 0.18]), 0.055, "link_base_geom")
    body = base
    for i in range(6):
        T = dh_link_transform(i, 0.0)  # Rot_x(α) Trans_x(a) Rot_z(θ) Trans_z(d)
        child = body.add_body(name=f"link{i + 1}", pos=T[:3, 3], quat=_quat(T[:3, :3]))
        child.gravcomp = 1.0
        lo, hi = JOINT_LIMITS[i]
        child.add_joint(name=JOINT_NAMES[i], type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                        range=[lo, hi], limited=mujoco.mjtLimited.mjLIMITED_TRUE, armature=0.1,
                        damping=1.0)
        child.explicitinertial = True
        child.mass = LINK_MASS[i]
        child.inertia = [0.01, 0.01, 0.01]
        # each link's capsule runs, in the parent's frame, from its origin to the child's origin
        if i > 0:
            _capsule(body, np.zeros(3), T[:3, 3], LINK_RADIUS[i - 1], f"link{i}_geom")
        body = child
    # link6: short wrist disk; the flange is link6's frame.
    _capsule(body, np.array([0, 0, -0.03]), np.array([0, 0, -0.005]), LINK_RADIUS[5],
             "link6_geom")
    flange = body.add_body(name="flange")
    flange.gravcomp = 1.0
    _add_gripper(flange)
    for i, name in enumerate(JOINT_NAMES):
        act = spec.add_actuator(name=f"act{i + 1}", target=name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=4000.0, kv=200.0)
        act.ctrlrange = list(JOINT_LIMITS[i])
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-300.0, 300.0]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    for side in ("left", "right"):
        act = spec.add_actuator(name=f"finger_{side}", target=f"{side}_finger_joint",
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=1500.0, kv=30.0)
        act.ctrlrange = [0.0, GRIPPER_STROKE / 2]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-FINGER_FORCE, FINGER_FORCE]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE


def _add_gripper(flange: mujoco.MjsBody) -> None:
    """G2 model: housing on the flange, two fingers sliding along ±y of the flange frame."""
    grip = flange.add_body(name="gripper")
    grip.gravcomp = 1.0
    grip.add_geom(name="gripper_housing", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[0.030, 0.055, HOUSING_LENGTH / 2], pos=[0, 0, HOUSING_LENGTH / 2],
                  mass=0.8, contype=ARM_CONTYPE, conaffinity=ARM_CONAFFINITY,
                  group=ROBOT_GROUP, rgba=[0.2, 0.2, 0.22, 1])
    grip.add_site(name="tcp", pos=[0, 0, GRIPPER_LENGTH])
    for side, sign in (("left", 1.0), ("right", -1.0)):
        finger = grip.add_body(name=f"{side}_finger", pos=[0, 0, HOUSING_LENGTH])
        finger.gravcomp = 1.0
        finger.add_joint(name=f"{side}_finger_joint", type=mujoco.mjtJoint.mjJNT_SLIDE,
                         axis=[0, sign, 0], range=[0.0, GRIPPER_STROKE / 2],
                         limited=mujoco.mjtLimited.mjLIMITED_TRUE, armature=0.05, damping=5.0)
        # finger qpos = distance of the pad's inner face from the gripper's centre plane.
        finger.add_geom(name=f"{side}_finger_link", type=mujoco.mjtGeom.mjGEOM_BOX,
                        size=[PAD_WIDTH / 2, PAD_THICKNESS / 2,
                              (FINGER_LENGTH - PAD_HEIGHT) / 2],
                        pos=[0, sign * (PAD_THICKNESS / 2 + 0.002),
                             (FINGER_LENGTH - PAD_HEIGHT) / 2],
                        mass=0.05, contype=ARM_CONTYPE, conaffinity=ARM_CONAFFINITY,
                        group=ROBOT_GROUP, rgba=[0.3, 0.3, 0.32, 1])
        finger.add_geom(name=f"{side}_pad", type=mujoco.mjtGeom.mjGEOM_BOX,
                        size=[PAD_WIDTH / 2, PAD_THICKNESS / 2, PAD_HEIGHT / 2],
                        pos=[0, sign * PAD_THICKNESS / 2, FINGER_LENGTH - PAD_HEIGHT / 2],
                        mass=0.03, contype=FINGER_CONTYPE, conaffinity=FINGER_CONAFFINITY,
                        condim=4, friction=[1.2, 0.02, 0.002], solref=[0.004, 1.0],
                        group=ROBOT_GROUP, rgba=[0.1, 0.1, 0.1, 1])


def build_arm_spec() -> mujoco.MjSpec:
    """A spec holding only the arm and gripper on a bare world (for kinematics tests)."""
    spec = mujoco.MjSpec()
    spec.modelname = "xarm6"
    spec.compiler.degree = False
    spec.option.timestep = 0.002
    add_xarm6(spec)
    return spec
