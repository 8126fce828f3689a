"""The twin as a loop :class:`~covillm.cell.loop.Cell`: its camera, its arm, its slots, and a
step check that asks the physics (never the commands) whether the part is in its slot."""

from __future__ import annotations

from covillm.cell.loop import Cell
from covillm.planning.plan import PlanStep
from covillm.twin.cell import TwinCell
from covillm.twin.success import part_in_slot


def twin_loop_cell(twin: TwinCell, in_order: bool = True) -> Cell:
    """``in_order``: a step also fails when a part inserted by an earlier step has moved out."""
    done: list[str] = []

    def verify(step: PlanStep) -> bool:
        ok = part_in_slot(twin.scene, step.component)
        if in_order:
            ok = ok and all(part_in_slot(twin.scene, name) for name in done)
        done.append(step.component)
        return ok

    return Cell(
        camera=twin.camera,
        robot=twin.robot,
        slot_pose=twin.scene.slot_pose,
        verify=verify,
        name="twin",
    )
