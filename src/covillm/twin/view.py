"""A 3D view of the twin cell: the arm, the gripper, the staged parts and the task board.

:class:`CellView` renders the scene from a free orbit camera looking at the middle of the
workspace, with MuJoCo's offscreen renderer (no shadows or reflections: about 0.1 s a 640x480
frame on one CPU core with Mesa's EGL, instead of 0.45 s). It makes its GL context on first use,
so it lives in the thread that renders (the one stepping the physics).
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
        lookat: Sequence[float] = (0.30, -0.18, 0.04),
        distance: float = 1.0,
        azimuth: float = 150.0,
        elevation: float = -45.0,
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
        flags = self._renderer.scene.flags  # no shadows or reflections: 4x faster on a CPU
        flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        rgb = np.asarray(self._renderer.render())
        return np.ascontiguousarray(rgb[:, :, ::-1])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
