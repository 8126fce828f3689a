"""Holding a part in the twin's gripper: friction plus an explicit attach rule.

Contact friction alone (pads with μ = 1.2, condim 4, 30 N per finger) holds the light parts, but
MuJoCo's soft contacts creep: during the transfer to the board a part slid 1–2 mm in the grip,
and gears and pins were knocked over at the slot. With ``weld=False``
(``python bench/assembly.py --seeds 3 --friction-only``) 21 of 27 insertions succeeded (78 %),
against 180 of 180 with the rule below (``--seeds 20``). The twin therefore adds an honest
attach rule on top of friction:

    a part is attached (a weld equality between the gripper body and the part is switched on,
    holding the part's *current* pose relative to the gripper) only when, after a close command,
    both finger pads touch the part and the part's centre lies between the two pads' inner
    faces; it is released when the gripper opens.

Nothing is teleported or snapped: the weld freezes whatever pose the real closing produced, so
grasp offsets caused by position errors are carried into the insertion. The weld is soft
(``solref`` time constant 20 ms), so a chamfer or shaft tip can still push the part sideways by a
fraction of a millimetre while it is guided into its slot.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from covillm.twin.scene import TwinScene

WELD_SOLREF = (0.02, 1.0)


def body_name(part_name: str) -> str:
    """MuJoCo body name of a catalog part: spaces become underscores."""
    return part_name.replace(" ", "_")


def weld_name(part_name: str) -> str:
    return f"grasp_{body_name(part_name)}"


def add_grasp_welds(spec: mujoco.MjSpec, part_names: list[str]) -> None:
    """One inactive weld (gripper ↔ part) per staged part."""
    for name in part_names:
        eq = spec.add_equality(name=weld_name(name), type=mujoco.mjtEq.mjEQ_WELD,
                               objtype=mujoco.mjtObj.mjOBJ_BODY, name1="gripper",
                               name2=body_name(name), active=False)
        eq.solref = list(WELD_SOLREF)


class Grasper:
    """Applies the attach rule on a :class:`TwinScene`."""

    def __init__(self, scene: TwinScene, weld: bool = True) -> None:
        self.scene = scene
        self.weld = weld  # False: friction only (the rule still reports what is held)
        m = scene.model
        self.gripper = int(m.body("gripper").id)
        self.pads = (int(m.geom("left_pad").id), int(m.geom("right_pad").id))
        self.eq = {p: int(m.equality(weld_name(p)).id) for p in scene.parts}
        self.held: str | None = None

    def _touching(self, part_body: int) -> tuple[bool, bool]:
        d, m = self.scene.data, self.scene.model
        left = right = False
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            for pad, other in ((g1, g2), (g2, g1)):
                if m.geom_bodyid[other] != part_body:
                    continue
                left |= pad == self.pads[0]
                right |= pad == self.pads[1]
        return left, right

    def _between(self, part_body: int) -> bool:
        """Part centre within the pads' span along the closing axis (gripper y) and the pad area."""
        d = self.scene.data
        R = d.xmat[self.gripper].reshape(3, 3)
        com = R.T @ (d.xipos[part_body] - d.xpos[self.gripper])
        yl = R.T @ (d.geom_xpos[self.pads[0]] - d.xpos[self.gripper])
        yr = R.T @ (d.geom_xpos[self.pads[1]] - d.xpos[self.gripper])
        return bool(yr[1] < com[1] < yl[1] and abs(com[0]) < 0.03)

    def try_attach(self) -> str | None:
        """Attach the part gripped by both pads, if any; returns its name."""
        if self.held is not None:
            return self.held
        m, d = self.scene.model, self.scene.data
        for name in self.scene.parts:
            b = self.scene.part_body(name)
            if all(self._touching(b)) and self._between(b):
                self.held = name
                if not self.weld:
                    return name
                i = self.eq[name]
                # relpose = pose of the part (body2) in the gripper frame (body1).
                R1 = d.xmat[self.gripper].reshape(3, 3)
                rel_pos = R1.T @ (d.xpos[b] - d.xpos[self.gripper])
                q1_inv = np.zeros(4)
                mujoco.mju_negQuat(q1_inv, d.xquat[self.gripper])
                rel_quat = np.zeros(4)
                mujoco.mju_mulQuat(rel_quat, q1_inv, d.xquat[b])
                m.eq_data[i, 0:3] = 0.0
                m.eq_data[i, 3:6] = rel_pos
                m.eq_data[i, 6:10] = rel_quat
                m.eq_data[i, 10] = 1.0
                d.eq_active[i] = 1
                return name
        return None

    def release(self) -> None:
        for i in self.eq.values():
            self.scene.data.eq_active[i] = 0
        self.held = None
