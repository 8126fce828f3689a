"""The twin D435's colour stream: RGB rendered with the colour imager's lens, then blur and noise.

The colour imager of a D435 sits beside the depth origin: ``T_depth_colour`` (here 15 mm along
+x, no rotation; the real device reports its own through librealsense extrinsics). The colour
optical frame is therefore ``T_world_colour = T_world_depth · T_depth_colour``. The lens is the
pinhole of :data:`D435_COLOUR_1280x720` set on the scene's ``d435`` MuJoCo camera for the render
(with the same ``sensorsize / focal / principal`` mapping as the depth renderer) and restored
after it, so both streams share one MuJoCo camera.

Image model (:class:`ColourModel`): a Gaussian blur of ``blur_px`` (the lens and demosaicing,
~1 px), then additive Gaussian noise of ``noise`` grey levels per channel (a D435 colour
sensor in office light shows 2–3), rounded and clipped to uint8.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray

from covillm.camera.base import CameraError, ColourFrame
from covillm.geometry.intrinsics import Intrinsics
from covillm.geometry.transforms import invert, make_T
from covillm.twin.depth_sensor import SimulatedD435

D435_COLOUR_1280x720 = Intrinsics(width=1280, height=720, fx=920.0, fy=920.0, ppx=640.0,
                                  ppy=360.0)
"""Typical D435 colour intrinsics at 1280x720 (1920x1080: fx ≈ 1380, scaled by 2/3)."""

T_DEPTH_COLOUR = make_T(None, [0.015, 0.0, 0.0])
"""The colour optical frame in the depth frame (the colour imager 15 mm to the right)."""

_OPTICAL_TO_MUJOCO = np.diag([1.0, -1.0, -1.0])
_PITCH = 1e-5


@dataclass(frozen=True)
class ColourModel:
    blur_px: float = 1.0
    noise: float = 2.5

    def apply(self, rgb: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
        img = rgb.astype(np.float32)
        if self.blur_px > 0:
            img = np.asarray(cv2.GaussianBlur(img, (0, 0), self.blur_px), dtype=np.float32)
        if self.noise > 0:
            img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(self.noise)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)


class ColourRenderer:
    """RGB of the scene from the ``d435`` camera with another lens, hiding the robot."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, intrinsics: Intrinsics,
                 camera: str = "d435", hidden_groups: tuple[int, ...] = (2,)) -> None:
        self.model, self.data, self.intrinsics = model, data, intrinsics
        self.cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self.cam_id < 0:
            raise CameraError(f"the MuJoCo model has no camera named {camera!r}")
        self.option = mujoco.MjvOption()
        for g in hidden_groups:
            self.option.geomgroup[g] = 0
        self.option.sitegroup[:] = 0
        w, h = intrinsics.width, intrinsics.height
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, w)
        model.vis.global_.offheight = max(model.vis.global_.offheight, h)
        try:
            self._renderer = mujoco.Renderer(model, h, w)
        except Exception as exc:  # GL failures come as several exception types
            raise CameraError(f"cannot create an offscreen MuJoCo renderer: {exc}") from exc

    def render(self, T_world_colour: NDArray[np.float64]) -> NDArray[np.uint8]:
        m, i, K = self.model, self.cam_id, self.intrinsics
        saved = (m.cam_sensorsize[i].copy(), m.cam_resolution[i].copy(),
                 m.cam_intrinsic[i].copy(), m.cam_pos[i].copy(), m.cam_quat[i].copy(),
                 m.cam_mode[i])
        w, h = K.width, K.height
        m.cam_mode[i] = mujoco.mjtCamLight.mjCAMLIGHT_FIXED
        m.cam_sensorsize[i] = (w * _PITCH, h * _PITCH)
        m.cam_resolution[i] = (w, h)
        m.cam_intrinsic[i] = (K.fx * _PITCH, K.fy * _PITCH, ((w - 1) / 2.0 - K.ppx) * _PITCH,
                              ((h - 1) / 2.0 - K.ppy) * _PITCH)
        T_mj = T_world_colour.copy()
        T_mj[:3, :3] = T_world_colour[:3, :3] @ _OPTICAL_TO_MUJOCO
        body = int(m.cam_bodyid[i])
        T_body_mj = invert(make_T(self.data.xmat[body].reshape(3, 3), self.data.xpos[body])) @ T_mj
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, T_body_mj[:3, :3].reshape(-1))
        m.cam_pos[i], m.cam_quat[i] = T_body_mj[:3, 3], quat
        cam_xpos, cam_xmat = self.data.cam_xpos[i].copy(), self.data.cam_xmat[i].copy()
        self.data.cam_xpos[i] = T_mj[:3, 3]
        self.data.cam_xmat[i] = T_mj[:3, :3].reshape(-1)
        try:
            self._renderer.update_scene(self.data, camera=i, scene_option=self.option)
            rgb = np.array(self._renderer.render(), dtype=np.uint8)
        finally:
            (m.cam_sensorsize[i], m.cam_resolution[i], m.cam_intrinsic[i], m.cam_pos[i],
             m.cam_quat[i], m.cam_mode[i]) = saved
            self.data.cam_xpos[i], self.data.cam_xmat[i] = cam_xpos, cam_xmat
        return rgb

    def close(self) -> None:
        self._renderer.close()


class SimulatedD435Colour(SimulatedD435):
    """The twin's D435 with its colour stream: :meth:`read_colour` renders at the current pose."""

    def __init__(self, *args: object, colour_intrinsics: Intrinsics = D435_COLOUR_1280x720,
                 colour_model: ColourModel | None = None, colour_seed: int = 0,
                 **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.colour_intrinsics = colour_intrinsics
        self.colour_model = colour_model or ColourModel()
        self.colour_rng = np.random.default_rng(colour_seed)
        self._colour: ColourRenderer | None = None
        self._aligned: ColourRenderer | None = None

    def read_colour(self, aligned: bool = False) -> ColourFrame:
        """Raw: the colour imager's lens and pose. Aligned: rendered from the depth origin with
        the depth intrinsics (what ``rs.align`` produces, without its holes)."""
        if aligned:
            if self._aligned is None:
                self._aligned = ColourRenderer(self.model, self.data, self.intrinsics,
                                               self.camera_name)
            rgb = self._aligned.render(self.T_world_camera())
            return ColourFrame(self.colour_model.apply(rgb, self.colour_rng), self.intrinsics,
                               np.eye(4), float(self.data.time))
        if self._colour is None:
            self._colour = ColourRenderer(self.model, self.data, self.colour_intrinsics,
                                          self.camera_name)
        rgb = self._colour.render(self.T_world_camera() @ T_DEPTH_COLOUR)
        image = self.colour_model.apply(rgb, self.colour_rng)
        return ColourFrame(image, self.colour_intrinsics, T_DEPTH_COLOUR.copy(),
                           float(self.data.time))

    def close(self) -> None:
        super().close()
        for r in (self._colour, self._aligned):
            if r is not None:
                r.close()
        self._colour = self._aligned = None
