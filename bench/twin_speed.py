"""Speed of the twin: one depth frame (render, D435 error model, software-device push) and physics.

Usage: ``MUJOCO_GL=egl .venv/bin/python bench/twin_speed.py [--frames N] [--seconds S]``

Prints the median and 90th percentile per depth-frame stage in milliseconds, the frame rate they
allow against the D435's 30 fps, and the physics real-time factor (simulated seconds per wall
second) of the full cell with ``mj_step`` (arm holding its pose, parts resting), and of two
arm moves through :class:`~covillm.twin.arm.TwinArm` (IK per 10 ms waypoint plus physics).
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from covillm.catalog import load_catalog
from covillm.robot.skills import go_to_scan_pose, top_down
from covillm.twin.arm import TwinArm
from covillm.twin.depth_sensor import SimulatedD435
from covillm.twin.scene import build_scene


def _stats(samples: list[float]) -> str:
    a = np.asarray(samples) * 1000.0
    return f"median {np.median(a):7.2f} ms   p90 {np.percentile(a, 90):7.2f} ms"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated physics seconds")
    args = parser.parse_args()

    parts = [p.name for p in load_catalog().parts if p.category != "gear"] + ["small gear"]
    scene = build_scene(parts, seed=0)
    cam = SimulatedD435(scene.model, scene.data, seed=0)
    render, noise, push = [], [], []
    images: list[np.ndarray] = []
    renderer = cam.renderer
    renderer.place(cam.T_world_camera())
    renderer.render()  # GL context and first upload
    for _ in range(args.frames):
        t0 = time.perf_counter()
        renderer.place(cam.T_world_camera())
        z = renderer.render()
        t1 = time.perf_counter()
        raw = cam.error.apply(z, cam.intrinsics, cam.rng)
        t2 = time.perf_counter()
        render.append(t1 - t0)
        noise.append(t2 - t1)
        images.append(raw)
    from covillm.camera.software import SoftwareDepthCamera

    feed = SoftwareDepthCamera(cam.intrinsics, iter(images))
    with feed:
        for _ in range(args.frames):
            t0 = time.perf_counter()
            feed.read()
            push.append(time.perf_counter() - t0)
    cam.close()
    total = np.median(render) + np.median(noise) + np.median(push)
    print(f"depth frame 640x480, {args.frames} frames, {len(parts)} parts staged")
    print(f"  render (MuJoCo EGL depth)   {_stats(render)}")
    print(f"  D435 error model            {_stats(noise)}")
    print(f"  software-device push        {_stats(push)}")
    print("  (a burst at rest renders once: the sensor re-renders only when pose or state change)")
    fps = 1 / total
    print(f"  total {total * 1000:.2f} ms/frame = {fps:.1f} fps ({fps / 30:.2f}x 30 fps)")

    model, data = scene.model, scene.data
    steps = int(args.seconds / model.opt.timestep)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    wall = time.perf_counter() - t0
    sim = steps * model.opt.timestep
    print(
        f"physics: {steps} steps of {model.opt.timestep * 1000:.1f} ms, {sim:.2f} s simulated in "
        f"{wall:.2f} s wall: real-time factor {sim / wall:.2f} "
        f"(nv = {model.nv}, ngeom = {model.ngeom})"
    )
    arm = TwinArm(scene)
    arm.connect()
    sim0 = arm.sim_time
    t0 = time.perf_counter()
    go_to_scan_pose(arm, scene.config)
    arm.move_to(top_down(0.35, 0.05, 0.30))
    wall = time.perf_counter() - t0
    sim = arm.sim_time - sim0
    print(
        f"arm moves (IK waypoints + physics): {sim:.2f} s simulated in {wall:.2f} s "
        f"wall: real-time factor {sim / wall:.2f} (stepping alone {sim / arm.wall_time:.2f})"
    )


if __name__ == "__main__":
    main()
