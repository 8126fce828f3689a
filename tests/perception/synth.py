"""Synthetic D435 depth frames of catalog-sized parts on a table, with exact ground truth.

The scene lives in the robot base frame: the table is the plane z = 0, parts stand on it at known
(x, y). A camera with D435 intrinsics (640x480, fx = fy = 384, pp = (320, 238)) looks down from
``camera_height`` above the table, optionally tilted. Depth is rendered by casting one ray per
pixel centre (vectorized numpy) against the analytic shapes:

* round pins: vertical cylinders (Ø8 / 12 / 16 mm, 50 mm tall);
* rectangular pins: boxes (8x7 / 12x8 / 16x10 mm, 50 mm tall), rotated by a yaw;
* gears: a 10 mm disc of the outer diameter (22 / 42 / 62 mm) with a 20 mm tall hub on top.

Then, like a real D435: a stereo shadow (pixels the right imager, 50 mm along +x, cannot see are
invalid), Gaussian depth noise with RMS = z² · 0.08 / (fx · 0.05), 1 mm quantization, isolated
dropouts and a few hole blobs on the table. The ground truth of a part is its top-face centre:
the base-frame point ``(x, y, top_height)`` and its projection into the image.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from covillm.camera.base import DepthFrame
from covillm.geometry.intrinsics import Intrinsics, d435_640x480
from covillm.geometry.transforms import T_from_xyz_rpy, invert, make_T, transform_point

BASELINE_M = 0.050
SUBPIXEL = 0.08


@dataclass(frozen=True)
class Part:
    """A part standing on the table at base-frame ``xy`` (m)."""

    name: str
    kind: str  # "round" | "rect" | "gear"
    size: tuple[float, ...]  # round: (d,), rect: (w, l), gear: (outer d, hub d)
    xy: tuple[float, float]
    yaw: float = 0.0
    height: float = 0.050

    @property
    def top_center(self) -> NDArray[np.float64]:
        return np.array([self.xy[0], self.xy[1], self.height])


def catalog_parts() -> list[Part]:
    """The nine catalog sizes on a 3x3 grid about (0.40, 0.00) m, 100-115 mm apart, so the outer
    ones stand up to ~160 mm off the optical axis (their sides show)."""
    return [
        Part("round 8", "round", (0.008,), (0.290, -0.110)),
        Part("round 12", "round", (0.012,), (0.400, -0.105)),
        Part("round 16", "round", (0.016,), (0.510, -0.115)),
        Part("rect 8x7", "rect", (0.008, 0.007), (0.285, 0.000), yaw=0.3),
        Part("rect 12x8", "rect", (0.012, 0.008), (0.400, 0.005), yaw=-0.5),
        Part("rect 16x10", "rect", (0.016, 0.010), (0.515, -0.005), yaw=1.1),
        Part("gear small", "gear", (0.022, 0.012), (0.290, 0.110), height=0.020),
        Part("gear medium", "gear", (0.042, 0.016), (0.400, 0.115), height=0.020),
        Part("gear large", "gear", (0.062, 0.020), (0.515, 0.115), height=0.020),
    ]


@dataclass
class Scene:
    frame: DepthFrame
    parts: list[Part]
    T_base_camera: NDArray[np.float64]
    T_flange_camera: NDArray[np.float64]
    depth_true_m: NDArray[np.float64] = field(repr=False)

    @property
    def truth_base(self) -> NDArray[np.float64]:
        """Top-face centres (N, 3) in the base frame."""
        return np.array([p.top_center for p in self.parts])

    @property
    def truth_pixels(self) -> NDArray[np.float64]:
        """Top-face centres projected into the image (N, 2)."""
        p_cam = transform_point(invert(self.T_base_camera), self.truth_base)
        return self.frame.intrinsics.project(p_cam)


T_FLANGE_CAMERA = T_from_xyz_rpy((0.068, 0.0, 0.032), (0.0, 0.0, -np.pi / 2))
"""A hand-eye pose like a D435 bracket on the flange: 68 mm off axis, 32 mm down, turned 90°."""


def camera_pose(
    camera_xy: tuple[float, float] = (0.40, 0.0), height: float = 0.40, tilt_deg: float = 0.0
) -> NDArray[np.float64]:
    """``T_base_camera`` looking straight down (optical axis −z of the base), then tilted about
    the camera's x and y axes by ``tilt_deg`` and ``tilt_deg / 2``."""
    down = make_T(np.diag([1.0, -1.0, -1.0]), (camera_xy[0], camera_xy[1], height))
    t = np.radians(tilt_deg)
    return down @ T_from_xyz_rpy((0, 0, 0), (t, t / 2, 0.0))


def _cylinder(o, d, cx, cy, r, z0, z1) -> NDArray[np.float64]:
    """Ray parameter of the first hit with a vertical closed cylinder, inf where missed."""
    ox, oy = o[:, 0] - cx, o[:, 1] - cy
    dx, dy = d[:, 0], d[:, 1]
    a = dx * dx + dy * dy
    b = 2 * (ox * dx + oy * dy)
    c = ox * ox + oy * oy - r * r
    disc = b * b - 4 * a * c
    t = np.full(len(o), np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_side = (-b - np.sqrt(disc)) / (2 * a)
        z = o[:, 2] + t_side * d[:, 2]
        side = (disc >= 0) & (t_side > 1e-9) & (z >= z0) & (z <= z1)
        t[side] = t_side[side]
        t_cap = (z1 - o[:, 2]) / d[:, 2]
        xc, yc = ox + t_cap * dx, oy + t_cap * dy
        cap = (t_cap > 1e-9) & (xc * xc + yc * yc <= r * r)
    return np.where(cap, np.minimum(t, t_cap), t)


def _box(o, d, cx, cy, yaw, w, length, h) -> NDArray[np.float64]:
    """Ray parameter of the first hit with a yawed box on the table (slab method)."""
    c, s = np.cos(-yaw), np.sin(-yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    ol = (o - np.array([cx, cy, 0.0])) @ R.T
    dl = d @ R.T
    lo = np.array([-w / 2, -length / 2, 0.0])
    hi = np.array([w / 2, length / 2, h])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - ol) / dl
        t2 = (hi - ol) / dl
    tn = np.nanmax(np.minimum(t1, t2), axis=1)
    tf = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (tn <= tf) & (tn > 1e-9)
    return np.where(hit, tn, np.inf)


def _radius(p: Part) -> float:
    return 0.5 * float(np.hypot(*p.size[:2])) if p.kind == "rect" else p.size[0] / 2


def _first_hit(o, d, parts: list[Part], table: bool = True) -> NDArray[np.float64]:
    t = np.full(len(d), np.inf)
    if table:
        with np.errstate(divide="ignore"):
            t_tab = -o[:, 2] / d[:, 2]
        t = np.where(t_tab > 0, t_tab, np.inf)
    # each ray's xy where it crosses z = 0 and z = the tallest top: a part can only be hit by
    # rays whose xy box between those heights overlaps the part's bounding circle
    top = max((p.height for p in parts), default=0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        xy0 = o[:, :2] - (o[:, 2] / d[:, 2])[:, None] * d[:, :2]
        xy1 = o[:, :2] + ((top - o[:, 2]) / d[:, 2])[:, None] * d[:, :2]
    lo, hi = np.minimum(xy0, xy1), np.maximum(xy0, xy1)
    for p in parts:
        r = _radius(p) + 1e-3
        x, y = p.xy
        k = np.flatnonzero(
            (lo[:, 0] <= x + r) & (hi[:, 0] >= x - r) & (lo[:, 1] <= y + r) & (hi[:, 1] >= y - r)
        )
        ok, dk = o[k], d[k]
        if p.kind == "round":
            tk = _cylinder(ok, dk, x, y, p.size[0] / 2, 0.0, p.height)
        elif p.kind == "rect":
            tk = _box(ok, dk, x, y, p.yaw, p.size[0], p.size[1], p.height)
        else:
            tk = np.minimum(
                _cylinder(ok, dk, x, y, p.size[0] / 2, 0.0, 0.010),
                _cylinder(ok, dk, x, y, p.size[1] / 2, 0.0, p.height),
            )
        t[k] = np.minimum(t[k], tk)
    return t


def render(
    parts: list[Part],
    T_base_camera: NDArray[np.float64],
    intrinsics: Intrinsics,
    shadow: bool = True,
) -> NDArray[np.float64]:
    """Exact depth (m, camera z) of every pixel centre; 0 where the right imager is occluded."""
    v, u = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width]
    xy = intrinsics.normalized(np.column_stack((u.ravel(), v.ravel())))
    rays_cam = np.column_stack((xy, np.ones(len(xy))))
    R, origin = T_base_camera[:3, :3], T_base_camera[:3, 3]
    d = rays_cam @ R.T
    o = np.broadcast_to(origin, d.shape)
    t = _first_hit(o, d, parts)  # camera z = t because the camera-frame ray has z = 1
    depth = np.where(np.isfinite(t), t, 0.0)
    if shadow:
        hit = o + t[:, None] * d
        right = transform_point(T_base_camera, [BASELINE_M, 0.0, 0.0])
        to_hit = hit - right
        s = _first_hit(np.broadcast_to(right, hit.shape), to_hit, parts, table=False)
        depth[s < 1 - 1e-6] = 0.0
    return depth.reshape(intrinsics.height, intrinsics.width)


def observe(
    true_m: NDArray[np.float64],
    intrinsics: Intrinsics,
    rng: np.random.Generator,
    noise: bool = True,
    holes: bool = True,
) -> NDArray[np.uint16]:
    """One raw D435-like image (depth units) of an exact depth map: noise, quantization, holes."""
    z = true_m.copy()
    if noise:
        z = z + rng.normal(size=z.shape) * (z**2 * SUBPIXEL / (intrinsics.fx * BASELINE_M))
    raw = np.round(z / intrinsics.depth_scale)
    raw[true_m <= 0] = 0
    if holes:
        raw[rng.random(raw.shape) < 0.01] = 0
        yy, xx = np.mgrid[0 : intrinsics.height, 0 : intrinsics.width]
        table = np.abs(true_m - np.median(true_m[true_m > 0])) < 0.03
        for k in rng.choice(np.flatnonzero(table), size=8, replace=False):
            cy, cx = divmod(int(k), intrinsics.width)
            r = rng.uniform(2.0, 5.0)
            raw[(yy - cy) ** 2 + (xx - cx) ** 2 <= r * r] = 0
    return np.clip(raw, 0, 65535).astype(np.uint16)


def make_scene(
    parts: list[Part] | None = None,
    *,
    tilt_deg: float = 0.0,
    camera_height: float = 0.40,
    camera_xy: tuple[float, float] = (0.40, 0.0),
    intrinsics: Intrinsics | None = None,
    noise: bool = True,
    holes: bool = True,
    shadow: bool = True,
    seed: int = 0,
) -> Scene:
    """Render a scene and wrap one noisy view as a :class:`DepthFrame` with the flange pose."""
    parts = catalog_parts() if parts is None else parts
    intr = intrinsics or d435_640x480()
    T_base_camera = camera_pose(camera_xy, camera_height, tilt_deg)
    true = render(parts, T_base_camera, intr, shadow=shadow)
    depth = observe(true, intr, np.random.default_rng(seed), noise, holes)
    T_base_flange = T_base_camera @ invert(T_FLANGE_CAMERA)
    frame = DepthFrame(depth=depth, intrinsics=intr, T_base_flange=T_base_flange)
    return Scene(frame, parts, T_base_camera, T_FLANGE_CAMERA.copy(), true)


def burst(scene: Scene, n: int, seed: int = 1) -> list[NDArray[np.uint16]]:
    """``n`` independent noisy views of the same scene (what a camera streams at one pose)."""
    rng = np.random.default_rng(seed)
    return [observe(scene.depth_true_m, scene.frame.intrinsics, rng) for _ in range(n)]
