"""The twin's D435: true depth rendered from the MuJoCo scene, then the D435's error model.

Rendering. A MuJoCo camera named ``d435`` is placed each frame at the flange's ``camera_optical``
site (RealSense optical frame: +z out of the lens, +x right, +y down). MuJoCo cameras look along
their −z with +y up, so ``R_world_mjcam = R_world_optical · diag(1, −1, −1)``. The lens is the
exact pinhole of :class:`~covillm.geometry.intrinsics.Intrinsics` through MuJoCo's camera
intrinsics (``sensorsize``, ``focal``, ``principal``): with a sensor of ``s`` metres per pixel,
``focal = (fx·s, fy·s)`` and ``principal = (((W−1)/2 − ppx)·s, ((H−1)/2 − ppy)·s)`` (MuJoCo
measures the principal offset from the image centre, x to the left and y up, pixel centres at
integer coordinates). MuJoCo's linearised depth is the distance along the optical axis, which is
exactly the RealSense ``Z``.

Error model (:class:`D435ErrorModel`), applied in disparity ``d = fx·B/Z`` (pixels):

* noise: ``d + N(0, σ_d)`` with ``σ_d`` = the subpixel accuracy, so that to first order
  ``RMS(Z) = Z² · σ_d / (fx · B)`` (Intel's depth-RMS formula);
* stereo shadow: the right imager sits ``B`` along +x; a left pixel ``u`` appears in the right image
  at ``r(u) = u − d(u)``. It is hidden from the right imager when a pixel further right in the same
  row lands at or left of it, ``min_{u' > u} r(u') ≤ r(u)`` (that pixel has larger disparity, so it
  is nearer), or when ``r(u) < 0`` (outside the right image: the D435's invalid left band);
* min-Z: disparities above the search range (126 px at 640x480) are not measured, so nothing
  nearer than ``fx·B/126`` (≈ 0.15 m) is reported;
* random dropouts with a given probability;
* quantisation to depth units (1 mm by default), 0 = no data.

:class:`SimulatedD435` delivers the result as real ``rs.depth_frame`` objects through
:class:`~covillm.camera.software.SoftwareDepthCamera`, so the librealsense filters and the
localization run on the twin exactly as on the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pyrealsense2 as rs
from numpy.typing import NDArray

from covillm.camera.base import Camera, CameraError
from covillm.camera.software import D435_BASELINE_M, SoftwareDepthCamera
from covillm.geometry.intrinsics import Intrinsics, d435_640x480
from covillm.geometry.transforms import invert, make_T

_OPTICAL_TO_MUJOCO = np.diag([1.0, -1.0, -1.0])
"""``R_optical_mjcam``: the MuJoCo camera frame (−z forward, +y up) in the optical frame."""

_SENSOR_PITCH_M = 1e-5
"""Nominal pixel pitch handed to MuJoCo; only the ratios focal/pitch matter."""


@dataclass(frozen=True)
class D435ErrorModel:
    """How a D435 corrupts true depth. Lengths in metres, disparities in pixels."""

    baseline_m: float = D435_BASELINE_M
    subpixel: float = 0.08
    max_disparity_px: float = 126.0
    dropout: float = 0.002
    stereo_shadow: bool = True
    far_m: float = 10.0

    def __post_init__(self) -> None:
        if self.baseline_m <= 0 or self.max_disparity_px <= 0 or self.far_m <= 0:
            raise CameraError("baseline, disparity range and far range must be positive")
        if self.subpixel < 0 or not 0.0 <= self.dropout < 1.0:
            raise CameraError("subpixel must be >= 0 and dropout in [0, 1)")

    def min_z(self, fx: float) -> float:
        """Nearest measurable depth ``fx · B / d_max`` (m)."""
        return fx * self.baseline_m / self.max_disparity_px

    def rms(self, z: float | NDArray[np.float64], fx: float) -> float | NDArray[np.float64]:
        """Expected depth RMS error ``z² · subpixel / (fx · B)`` (m)."""
        return np.asarray(z) ** 2 * self.subpixel / (fx * self.baseline_m)

    def apply(
        self, z_true: NDArray[np.floating], intrinsics: Intrinsics, rng: np.random.Generator
    ) -> NDArray[np.uint16]:
        """Raw D435 depth units (uint16, 0 = no data) for a true depth image in metres."""
        z = np.asarray(z_true, dtype=np.float32)
        fb = np.float32(intrinsics.fx * self.baseline_m)
        valid = (z > 0.0) & (z < self.far_m)  # NaN compares False
        disparity = np.zeros_like(z)
        np.divide(fb, z, out=disparity, where=valid)
        valid &= disparity <= self.max_disparity_px
        if self.stereo_shadow:
            valid &= ~stereo_shadow_mask(disparity, valid)
        if self.subpixel:
            noise = rng.standard_normal(z.shape, dtype=np.float32)
            disparity += noise * np.float32(self.subpixel)
        valid &= disparity > 0.0
        if self.dropout:
            valid &= rng.random(z.shape, dtype=np.float32) >= self.dropout
        units = np.zeros_like(z)
        np.divide(fb / np.float32(intrinsics.depth_scale), disparity, out=units, where=valid)
        np.rint(units, out=units)
        return np.clip(units, 0, np.iinfo(np.uint16).max).astype(np.uint16)


def stereo_shadow_mask(disparity: NDArray[np.floating], valid: NDArray[np.bool_]) -> NDArray:
    """Pixels of the left (depth-origin) image that the right imager cannot see.

    ``r(u) = u − d(u)`` is each pixel's column in the right image. A pixel is occluded when some
    valid pixel to its right in the same row has ``r ≤ r(u)`` (a suffix minimum along the row),
    and it is outside the right image when ``r(u) < 0``. Invalid pixels never occlude.
    """
    w = disparity.shape[1]
    r = np.arange(w, dtype=disparity.dtype)[None, :] - disparity
    r[~valid] = np.inf
    suffix_min = np.minimum.accumulate(r[:, ::-1], axis=1)[:, ::-1]
    right_of = np.empty_like(r)
    right_of[:, :-1] = suffix_min[:, 1:]
    right_of[:, -1] = np.inf
    return valid & ((right_of <= r - 1e-4) | (r < -0.5))


class DepthRenderer:
    """True depth (m along the optical axis, 0 = nothing) of a MuJoCo scene from one camera.

    The camera named ``camera`` gets the pinhole ``intrinsics`` (set on the model) and is moved
    with :meth:`place`. Geoms in ``hidden_groups`` are not seen (group 2: the arm and gripper,
    which the flange-mounted D435 looks past). An offscreen GL context is needed
    (``MUJOCO_GL=egl`` or ``osmesa``).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        intrinsics: Intrinsics,
        camera: str = "d435",
        near_m: float = 0.02,
        hidden_groups: tuple[int, ...] = (2,),
    ) -> None:
        self.model, self.data, self.intrinsics = model, data, intrinsics
        self.scene_option = mujoco.MjvOption()
        for g in hidden_groups:
            self.scene_option.geomgroup[g] = 0
        self.scene_option.sitegroup[:] = 0  # sites are markers, not surfaces
        self.cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if self.cam_id < 0:
            raise CameraError(f"the MuJoCo model has no camera named {camera!r}")
        w, h, s = intrinsics.width, intrinsics.height, _SENSOR_PITCH_M
        i = self.cam_id
        model.cam_mode[i] = mujoco.mjtCamLight.mjCAMLIGHT_FIXED
        model.cam_sensorsize[i] = (w * s, h * s)
        model.cam_resolution[i] = (w, h)
        model.cam_intrinsic[i] = (
            intrinsics.fx * s,
            intrinsics.fy * s,
            ((w - 1) / 2.0 - intrinsics.ppx) * s,
            ((h - 1) / 2.0 - intrinsics.ppy) * s,
        )
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, w)
        model.vis.global_.offheight = max(model.vis.global_.offheight, h)
        if model.vis.map.znear * model.stat.extent > near_m:
            model.vis.map.znear = near_m / model.stat.extent
        self.far_m = float(model.vis.map.zfar * model.stat.extent)
        try:
            self._renderer = mujoco.Renderer(model, h, w)
        except Exception as exc:  # GL context failures come as several exception types
            raise CameraError(f"cannot create an offscreen MuJoCo renderer: {exc}") from exc
        self._renderer.enable_depth_rendering()

    def place(self, T_world_camera: NDArray[np.float64]) -> None:
        """Put the camera's optical frame at ``T_world_camera`` (model and data both updated)."""
        T_world_mj = T_world_camera.copy()
        T_world_mj[:3, :3] = T_world_camera[:3, :3] @ _OPTICAL_TO_MUJOCO
        body = int(self.model.cam_bodyid[self.cam_id])
        T_world_body = make_T(self.data.xmat[body].reshape(3, 3), self.data.xpos[body])
        T_body_mj = invert(T_world_body) @ T_world_mj
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, T_body_mj[:3, :3].reshape(-1))
        self.model.cam_pos[self.cam_id] = T_body_mj[:3, 3]
        self.model.cam_quat[self.cam_id] = quat
        self.data.cam_xpos[self.cam_id] = T_world_mj[:3, 3]
        self.data.cam_xmat[self.cam_id] = T_world_mj[:3, :3].reshape(-1)

    def render(self) -> NDArray[np.float32]:
        self._renderer.update_scene(self.data, camera=self.cam_id, scene_option=self.scene_option)
        z = np.array(self._renderer.render(), dtype=np.float32)
        z[z >= 0.999 * self.far_m] = 0.0
        return z

    def close(self) -> None:
        self._renderer.close()


class SimulatedD435(Camera):
    """A D435 on the twin's flange, delivering librealsense depth frames.

    Each :meth:`read` renders the scene from the ``site`` (the optical frame carried by the
    flange; or a pose fixed with :meth:`hold_at`), corrupts it with ``error`` (seeded), and
    pushes it through a software device.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        intrinsics: Intrinsics | None = None,
        error: D435ErrorModel | None = None,
        seed: int = 0,
        camera: str = "d435",
        site: str = "camera_optical",
        fps: int = 30,
    ) -> None:
        self.model, self.data = model, data
        self._intrinsics = intrinsics or d435_640x480()
        self.error = error or D435ErrorModel()
        self.rng = np.random.default_rng(seed)
        self.camera_name = camera
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            raise CameraError(f"the MuJoCo model has no site named {site!r}")
        self._renderer: DepthRenderer | None = None
        self.fixed_pose: NDArray[np.float64] | None = None
        self._last: tuple[bytes, NDArray[np.float32]] | None = None
        self.stream = SoftwareDepthCamera(
            self._intrinsics, self.next_image, fps=fps, baseline_m=self.error.baseline_m
        )

    @property
    def intrinsics(self) -> Intrinsics:
        return self._intrinsics

    @property
    def renderer(self) -> DepthRenderer:
        if self._renderer is None:
            self._renderer = DepthRenderer(
                self.model, self.data, self._intrinsics, self.camera_name
            )
        return self._renderer

    def hold_at(self, T_world_camera: NDArray[np.float64] | None) -> None:
        """Fix the camera at a pose (a camera on a stand), or ``None`` to follow the site again."""
        self.fixed_pose = None if T_world_camera is None else np.array(T_world_camera, dtype=float)

    def T_world_camera(self) -> NDArray[np.float64]:
        """The optical frame's pose in the world: the site's at the current joint positions, or
        the pose given to :meth:`hold_at`."""
        if self.fixed_pose is not None:
            return self.fixed_pose.copy()
        mujoco.mj_kinematics(self.model, self.data)
        return make_T(
            self.data.site_xmat[self.site_id].reshape(3, 3), self.data.site_xpos[self.site_id]
        )

    def true_depth(self) -> NDArray[np.float32]:
        """Noise-free depth (m along the optical axis, 0 = nothing) at the current pose.

        The scene is rendered again only when the camera pose or the simulation state (joint
        and mocap positions) changed since the last call; a burst at rest renders once.
        """
        T = self.T_world_camera()
        d = self.data
        key = b"".join(a.tobytes() for a in (T, d.qpos, d.mocap_pos, d.mocap_quat))
        if self._last is None or self._last[0] != key:
            renderer = self.renderer
            renderer.place(T)
            self._last = (key, renderer.render())
        return self._last[1].copy()

    def next_image(self) -> NDArray[np.uint16]:
        """One raw D435 image (depth units) at the current pose."""
        return self.error.apply(self.true_depth(), self._intrinsics, self.rng)

    def start(self) -> None:
        self.stream.start()

    def stop(self) -> None:
        self.stream.stop()

    def read(self) -> rs.depth_frame:
        return self.stream.read()

    def close(self) -> None:
        """Stop streaming and free the GL context."""
        self.stop()
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
