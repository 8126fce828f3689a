"""A 3D view of the twin cell: the arm, the gripper, the staged parts and the task board.

:class:`CellView` renders the scene from a free orbit camera looking at the middle of the
workspace, with MuJoCo's offscreen renderer. It makes its GL context on first use, so it lives in
the thread that renders (the one stepping the physics).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import NDArray


class CellView:
    """BGR renders of a MuJoCo scene from a fixed orbit camera (``lookat`` in the base frame, m;
    ``distance`` m, ``azimuth``/``elevation`` degrees)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        size: tuple[int, int] = (640, 480),
        lookat: Sequence[float] = (0.35, 0.0, 0.08),
        distance: float = 1.05,
        azimuth: float = 200.0,
        elevation: float = -32.0,
    ) -> None:
        self.model, self.data = model, data
        self.width, self.height = size
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = lookat
        self.camera.distance = distance
        self.camera.azimuth = azimuth
        self.camera.elevation = elevation
        self._renderer: mujoco.Renderer | None = None

    def render(self) -> NDArray[np.uint8]:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, self.height, self.width)
        self._renderer.update_scene(self.data, camera=self.camera)
        rgb = np.asarray(self._renderer.render())
        return np.ascontiguousarray(rgb[:, :, ::-1])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
