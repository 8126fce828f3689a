"""The real cell behind the console: the D435 on the flange and the xArm 6 of the config.

No physics check exists on the real cell (``verify=None``: steps are reported "not checked") and
no 3D view is rendered yet.
"""

from __future__ import annotations

from covillm.cell.loop import Cell
from covillm.config import CellConfig
from covillm.console.session import CellFactory, CellHandle


def real_factory(config: CellConfig) -> CellFactory:
    """Each run connects the arm and opens the camera of ``config``; closing releases the arm."""

    def make(n: int) -> CellHandle:
        from covillm.calibration.board_pose import slot_pose
        from covillm.camera.realsense import RealSenseCamera
        from covillm.robot.factory import make_robot

        robot = make_robot(config)
        camera = RealSenseCamera(config.camera)
        robot.connect()
        cell = Cell(camera=camera, robot=robot, slot_pose=lambda s: slot_pose(s, config),
                    verify=None, name="cell")
        return CellHandle(cell=cell, robot=robot, close=robot.disconnect,
                          info={"config": "real cell"})

    return make
