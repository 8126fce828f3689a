"""Pick-and-place in the twin: the attach rule, insertion and the physics success check."""

from __future__ import annotations

import numpy as np
import pytest

from covillm.catalog import load_catalog
from covillm.robot import skills
from covillm.twin.arm import TwinArm
from covillm.twin.grasp import weld_name
from covillm.twin.scene import build_scene
from covillm.twin.success import part_in_slot, slot_error


@pytest.mark.parametrize(("name", "seed"), [("big gear", 3), ("small rectangular pin", 5)])
def test_pick_and_insert(name: str, seed: int) -> None:
    part = load_catalog().get(name)
    scene = build_scene([name, "medium circular pin"], seed=seed)
    arm = TwinArm(scene)
    arm.connect()
    skills.go_to_scan_pose(arm, scene.config)
    assert not part_in_slot(scene, name)
    skills.pick(arm, scene.part_pose(name)[:3, 3], part, scene.config)
    assert arm.held_part == name
    # lifted with the gripper, still upright
    T = scene.part_pose(name)
    assert T[2, 3] > scene.config.robot.surface_z + 0.05 and T[2, 2] > 0.999
    skills.place(arm, scene.slot_pose(part.slot), part, scene.config)
    assert arm.held_part is None
    assert scene.data.eq_active[scene.model.equality(weld_name(name)).id] == 0
    arm.wait(0.3)
    assert part_in_slot(scene, name), slot_error(scene, name)
    assert slot_error(scene, name).lateral < 0.25e-3
    # the other part was not disturbed
    assert not part_in_slot(scene, "medium circular pin")


def test_attach_needs_both_pads_on_the_part() -> None:
    name = "big circular pin"
    scene = build_scene([name], seed=1)
    arm = TwinArm(scene)
    arm.connect()
    p = scene.part_pose(name)[:3, 3]
    L = scene.config.robot.gripper_length
    # pads 40 mm beside the pin (across the closing axis): closing touches nothing, holds nothing
    arm.set_gripper(0.03)
    arm.move_to(skills.top_down(p[0] + 0.04, p[1], 0.05 - 0.022 + L + 0.05), speed=0.1)
    arm.move_to(skills.top_down(p[0] + 0.04, p[1], 0.05 - 0.022 + L), speed=0.03)
    arm.close_gripper()
    assert arm.held_part is None
    arm.open_gripper()
    arm.move_to(skills.top_down(p[0] + 0.04, p[1], 0.05 - 0.022 + L + 0.05), speed=0.1)
    # centred on it: held
    arm.move_to(skills.top_down(p[0], p[1], 0.05 - 0.022 + L + 0.05), speed=0.1)
    arm.set_gripper(0.04)
    arm.move_to(skills.top_down(p[0], p[1], 0.05 - 0.022 + L), speed=0.03)
    arm.close_gripper()
    assert arm.held_part == name
    assert abs(arm.gripper_width() - 0.016) < 2e-3


def test_success_check_rejects_a_part_beside_its_slot() -> None:
    name = "small circular pin"
    scene = build_scene([name], seed=0)
    T_slot = scene.slot_pose("round_8")
    # put the pin standing on the plate 3 mm beside its hole
    b = scene.part_body(name)
    adr = scene.model.jnt_qposadr[scene.model.body_jntadr[b]]
    scene.data.qpos[adr : adr + 3] = T_slot[:3, 3] + [0.0, 0.008, 0.0005]
    scene.data.qpos[adr + 3 : adr + 7] = [1, 0, 0, 0]
    arm = TwinArm(scene)
    arm.wait(0.3)
    e = slot_error(scene, name)
    assert abs(e.depth - load_catalog().board.hole_depth) < 1e-3
    assert not part_in_slot(scene, name)
    assert np.isclose(e.lateral, 0.008, atol=1e-3)


def test_friction_only_grasp_lifts_without_a_weld() -> None:
    name = "medium circular pin"
    part = load_catalog().get(name)
    scene = build_scene([name], seed=2)
    arm = TwinArm(scene, weld_grasp=False)
    arm.connect()
    skills.pick(arm, scene.part_pose(name)[:3, 3], part, scene.config)
    assert arm.held_part == name
    assert scene.data.eq_active[scene.model.equality(weld_name(name)).id] == 0
    assert scene.part_pose(name)[2, 3] > scene.config.robot.surface_z + 0.05


def test_centring_pick_removes_an_offset_across_the_fingers() -> None:
    name = "big circular pin"
    part = load_catalog().get(name)
    scene = build_scene([name], seed=4)
    arm = TwinArm(scene)
    arm.connect()
    p = scene.part_pose(name)[:3, 3]
    skills.pick(arm, [p[0] + 0.003, p[1], 0.0], part, scene.config)  # 3 mm off along x
    g = scene.model.body("gripper").id
    offset = scene.part_pose(name)[:2, 3] - scene.data.xpos[g][:2]
    assert np.linalg.norm(offset) < 5e-4
