"""Cost of localization against the bare librealsense filter chain, per 640x480 frame, one core.

Usage: ``.venv/bin/python bench/localize.py [--frames 200] [--profile 50] [--platform]``

A synthetic D435 scene (table 0.40 m below the camera, tilted 1°, raised blocks, per-pixel noise
σ = z² · 0.08 / (fx · B) ≈ 0.67 mm, 1 % dropouts) is streamed through a software device. For every
frame it times

* chain — ``FilterChain.process`` alone (disparity → spatial → temporal → hole fill → depth);
* whole — the chain, the copy to a ``DepthFrame``, and ``localize`` (surface, mask, contours,
  Eye2Hand), with its own chain instance on the same frame,

the two in alternating order (so neither always runs in the caches the other leaves), and prints
the medians and their ratio (target: whole ≤ 1.6 × chain), then the median and mean
time of each stage of the whole (``localize(..., timings=)``). The process is pinned to
one CPU with OpenCV, OpenMP and BLAS limited to one thread. ``--profile N`` then profiles ``N``
calls of ``localize`` with cProfile and lists where its time goes, by perception module.
``--clock cpu`` times chain and whole by the process's CPU time (``time.process_time``) instead
of the wall clock: on a machine shared with other jobs the wall clock also counts the time the
process waits for the core, which lands on chain and whole at random.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import time
from collections import defaultdict

import cv2
import numpy as np
import pyrealsense2 as rs

from covillm.camera.base import DepthFrame
from covillm.camera.software import D435_BASELINE_M, SoftwareDepthCamera
from covillm.config import FilterSettings, LocalizationSettings
from covillm.geometry.intrinsics import d435_640x480
from covillm.geometry.transforms import T_from_xyz_rpy
from covillm.perception.capture import to_depth_frame
from covillm.perception.denoise import FilterChain
from covillm.perception.localize import Localization, localize

TARGET_RATIO = 1.6
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")
INTR = d435_640x480()
BLOCKS = [  # u0, v0, width, height (px), top above the table (m)
    (80, 90, 60, 40, 0.030),
    (250, 70, 36, 36, 0.020),
    (420, 110, 90, 28, 0.045),
    (120, 300, 24, 70, 0.050),
    (330, 280, 55, 55, 0.012),
    (500, 330, 40, 40, 0.025),
]
PLATFORM = [  # --platform: a 40 mm platform (~0.2 x 0.1 m) with two parts on it
    (170, 360, 230, 112, 0.040),
    (220, 400, 30, 30, 0.020),
    (300, 410, 40, 25, 0.030),
]


def scene_frames(n: int, seed: int = 0, platform: bool = False) -> list[np.ndarray]:
    """``n`` noisy uint16 (1 mm) frames of one static scene (with ``platform``: and a raised
    platform with two parts on it, heights added up)."""
    rng = np.random.default_rng(seed)
    v, _ = np.mgrid[0 : INTR.height, 0 : INTR.width].astype(float)
    z = 0.40 + np.tan(np.radians(1.0)) * (v - INTR.ppy) / INTR.fy * 0.40
    for u0, v0, w, h, top in BLOCKS + (PLATFORM if platform else []):
        z[v0 : v0 + h, u0 : u0 + w] -= top
    sigma = z**2 * 0.08 / (INTR.fx * D435_BASELINE_M)
    frames = []
    for _ in range(n):
        noisy = (z + rng.normal(0.0, 1.0, z.shape) * sigma) / INTR.depth_scale
        noisy[rng.random(z.shape) < 0.01] = 0.0
        frames.append(np.round(noisy).astype(np.uint16))
    return frames


def pin_one_core() -> int:
    """One CPU, one thread everywhere; re-executes itself once so BLAS sees the variables."""
    if any(os.environ.get(var) != "1" for var in THREAD_VARS):
        env = {**os.environ, **dict.fromkeys(THREAD_VARS, "1")}
        os.execve(sys.executable, [sys.executable, *sys.argv], env)
    cv2.setNumThreads(1)
    core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    return core


CLOCK = time.perf_counter
"""The clock chain and whole are timed by (``--clock``)."""


def _chain(raw: rs.frame, chain: FilterChain) -> float:
    """Seconds of the bare filter chain on one frame."""
    t0 = CLOCK()
    chain.process(raw)
    return CLOCK() - t0


def _whole(
    raw: rs.frame,
    cam: SoftwareDepthCamera,
    chain: FilterChain,
    settings: LocalizationSettings,
    T: tuple[np.ndarray, np.ndarray],
) -> tuple[float, DepthFrame, dict[str, float], Localization]:
    """Seconds of the whole localization of one frame: its own chain, the copy to a
    ``DepthFrame`` and ``localize`` with Eye2Hand; the frame, the stage times, the result."""
    t0 = CLOCK()
    p0 = time.perf_counter()
    filtered = chain.process(raw)
    t_filtered = time.perf_counter()
    frame = to_depth_frame(filtered, cam, T[0])
    timings = {"chain": t_filtered - p0, "copy": time.perf_counter() - t_filtered}
    result = localize(frame, settings, T[1], timings=timings)
    return CLOCK() - t0, frame, timings, result


def run(
    n_frames: int, settings: LocalizationSettings, warmup: int = 10, platform: bool = False
) -> tuple[list[float], list[float], DepthFrame, dict[str, list[float]]]:
    frames = scene_frames(n_frames + warmup, platform=platform)
    T = T_from_xyz_rpy([0.4, 0.0, 0.45], [np.pi, 0.0, 0.0]), np.eye(4)  # base←flange←camera
    chain_only = FilterChain.from_settings(FilterSettings())
    chain_whole = FilterChain.from_settings(FilterSettings())
    t_chain, t_whole = [], []
    stages: dict[str, list[float]] = defaultdict(list)
    last: DepthFrame | None = None
    with SoftwareDepthCamera(INTR, frames) as cam:
        for k in range(n_frames + warmup):
            raw = cam.read()
            # Alternate which of the two runs first, so that neither always finds the caches
            # in the state the other one leaves them in.
            if k % 2:
                t_whole_k, last, timings, result = _whole(raw, cam, chain_whole, settings, T)
                t_chain_k = _chain(raw, chain_only)
            else:
                t_chain_k = _chain(raw, chain_only)
                t_whole_k, last, timings, result = _whole(raw, cam, chain_whole, settings, T)
            if k >= warmup:
                t_chain.append(t_chain_k)
                t_whole.append(t_whole_k)
                for name, dt in timings.items():
                    stages[name].append(dt)
    assert last is not None
    n_parts = len(BLOCKS) + (len(PLATFORM) - 1 if platform else 0)
    print(
        f"parts found in the last frame: {len(result.detections)} (scene has {n_parts}); "
        f"supports: {len(result.supports)}"
    )
    return t_chain, t_whole, last, stages


def profile(frame: DepthFrame, settings: LocalizationSettings, calls: int) -> None:
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(calls):
        localize(frame, settings, np.eye(4))
    profiler.disable()
    stats = pstats.Stats(profiler)
    total = sum(v[3] for k, v in stats.stats.items() if k[2] == "localize")  # type: ignore[attr-defined]
    by_function: dict[str, float] = defaultdict(float)
    for (path, _line, name), (_cc, _nc, _tt, ct, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        if "covillm" in path and name != "localize":
            module = path.split("covillm/")[-1]
            by_function[f"{module}:{name}"] += ct
    print(f"\nlocalize() profile over {calls} calls, {1000 * total / calls:.2f} ms per call;")
    print("cumulative time per covillm function (nested calls overlap):")
    for key, ct in sorted(by_function.items(), key=lambda kv: -kv[1])[:12]:
        print(f"  {1000 * ct / calls:7.2f} ms  {100 * ct / total:5.1f} %  {key}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--profile", type=int, default=50, help="localize() calls to profile")
    parser.add_argument(
        "--surface", choices=["plane", "mode"], default=LocalizationSettings().surface,
        help="surface model: plane (RANSAC, the config default) or mode (the paper's d_s)",
    )
    parser.add_argument(
        "--platform", action="store_true",
        help="add a 40 mm platform with two parts on it (the support detection's full path)",
    )
    parser.add_argument("--no-supports", action="store_true", help="supports = false")
    parser.add_argument(
        "--clock", choices=["wall", "cpu"], default="wall",
        help="time chain and whole by the wall clock or by the process's CPU time",
    )
    args = parser.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    settings = LocalizationSettings(surface=args.surface, supports=not args.no_supports)
    core = pin_one_core()
    t_chain, t_whole, last, stages = run(args.frames, settings, platform=args.platform)
    chain_ms = 1000 * float(np.median(t_chain))
    whole_ms = 1000 * float(np.median(t_whole))
    ratio = whole_ms / chain_ms
    print(
        f"{args.frames} frames 640x480, surface={args.surface}, supports={settings.supports}, "
        f"platform={args.platform}, clock={args.clock}, one core (cpu {core}), "
        f"cv2 threads {cv2.getNumThreads()}"
    )
    print(f"filter chain          median {chain_ms:7.2f} ms   p90 "
          f"{1000 * np.percentile(t_chain, 90):7.2f} ms")
    print(f"whole localization    median {whole_ms:7.2f} ms   p90 "
          f"{1000 * np.percentile(t_whole, 90):7.2f} ms")
    verdict = "meets" if ratio <= TARGET_RATIO else "misses"
    print(f"ratio whole / chain   {ratio:.2f}  ({verdict} the target ≤ {TARGET_RATIO})")
    print("per stage of the whole ('chain' is the whole's own filter pass, 'copy' the DepthFrame")
    print("copy, 'height' includes marking invalid pixels NaN; means add up, medians do not):")
    print(f"  {'stage':<9} {'median':>8}    {'mean':>8}    {'mean / chain':>12}")
    for name, ts in stages.items():
        med, mean = 1000 * float(np.median(ts)), 1000 * float(np.mean(ts))
        print(f"  {name:<9} {med:8.2f} ms {mean:8.2f} ms  {mean / chain_ms:8.2f} x")
    local = sum(np.array(ts) for name, ts in stages.items() if name not in ("chain", "copy"))
    print(f"  localize() alone: median {1000 * np.median(local):.2f} ms per frame")
    if args.profile > 0:
        profile(last, settings, args.profile)


if __name__ == "__main__":
    main()
