"""Localization on real RealSense frames, scored against a hand annotation.

    .venv/bin/python bench/real_frames.py [--shared /work/shared] [--out docs/img]

For each frame in ``shared/data/realsense`` (single frames, so no filters: the numpy path runs
straight on the :class:`DepthFrame` at its own 1280x720 resolution, with the default
``LocalizationSettings``) it prints how many of the objects a person counts were found on their
own, found merged with an object they touch, missed, and how many detections are false, split
pieces of one object, and the time taken; it writes the operator overlay to
``<out>/real_<name>.png``. A second table gives the synthetic reference: the nine catalog parts
of ``tests/perception/synth.py`` at 400 mm, level and tilted, raw and filtered (overlay
``<out>/synthetic_catalog.png``).

Scoring (annotation: ``tests/perception/data/real_frames.json``): a detection belongs to the
object whose box holds its centroid (the nearest box centre if several do); a detection in no
object box and no ignore box is false. An object without a detection of its own is *merged* when
a detection belonging to an object it touches (transitively) covers at least 20 % of one of its
boxes, otherwise *missed*. Extra detections on one object are *splits*.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT / "src", ROOT):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from covillm.camera.base import DepthFrame  # noqa: E402
from covillm.config import LocalizationSettings  # noqa: E402
from covillm.geometry.intrinsics import Intrinsics  # noqa: E402
from covillm.perception.localize import Localization, localize  # noqa: E402
from covillm.perception.overlay import write_overlay  # noqa: E402

ANNOTATION = ROOT / "tests" / "perception" / "data" / "real_frames.json"
FRAMES = ("tabletop01", "tabletop02", "bin03", "oblique05")
MERGE_COVER = 0.2

Box = tuple[int, int, int, int]


@dataclass
class FrameScore:
    name: str
    counted: int
    separate: list[str] = field(default_factory=list)
    merged: list[str] = field(default_factory=list)
    missed: list[str] = field(default_factory=list)
    false: list[int] = field(default_factory=list)
    splits: int = 0
    detections: int = 0
    seconds: float = 0.0

    @property
    def passed(self) -> bool:
        return not self.missed and not self.false


def load_annotation(path: Path = ANNOTATION) -> dict[str, dict]:
    return json.loads(path.read_text())["frames"]


def load_frame(realsense_dir: Path, name: str) -> DepthFrame:
    depth = cv2.imread(str(realsense_dir / f"{name}_depth.png"), cv2.IMREAD_UNCHANGED)
    intr = Intrinsics.from_json(realsense_dir / f"{name}_intrinsics.json")
    return DepthFrame(depth=depth, intrinsics=intr)


def _inside(p: tuple[float, float], b: Box) -> bool:
    return b[0] <= p[0] < b[2] and b[1] <= p[1] < b[3]


def _touch_groups(names: list[str], pairs: list[list[str]]) -> dict[str, int]:
    group = {n: i for i, n in enumerate(names)}
    for chain in pairs:
        for other in chain[1:]:
            a, b = group[chain[0]], group[other]
            for n, g in group.items():
                if g == b:
                    group[n] = a
    return group


def score(loc: Localization, ann: dict, name: str = "") -> FrameScore:
    objects: dict[str, list[Box]] = {k: [tuple(b) for b in v] for k, v in ann["objects"].items()}
    names = list(objects)
    group = _touch_groups(names, ann.get("touching", []))
    result = FrameScore(name, counted=len(names), detections=len(loc.detections))
    owner: dict[int, str] = {}
    for det in loc.detections:
        best, best_d = None, np.inf
        for obj, boxes in objects.items():
            for b in boxes:
                if _inside(det.pixel, b):
                    d = np.hypot(det.pixel[0] - (b[0] + b[2]) / 2, det.pixel[1] - (b[1] + b[3]) / 2)
                    if d < best_d:
                        best, best_d = obj, d
        if best is not None:
            owner[det.id] = best
        elif not any(_inside(det.pixel, tuple(b)) for b in ann.get("ignore", [])):
            result.false.append(det.id)
    shape = loc.mask.shape
    for obj in names:
        own = [i for i, o in owner.items() if o == obj]
        if own:
            result.separate.append(obj)
            result.splits += len(own) - 1
            continue
        merged = False
        for det in loc.detections:
            other = owner.get(det.id)
            if other is None or group[other] != group[obj]:
                continue
            m = det.mask(shape)
            for x0, y0, x1, y1 in objects[obj]:
                if m[y0:y1, x0:x1].mean() >= MERGE_COVER:
                    merged = True
        (result.merged if merged else result.missed).append(obj)
    return result


def run(
    realsense_dir: Path, out_dir: Path | None, settings: LocalizationSettings
) -> list[FrameScore]:
    ann = load_annotation()
    scores = []
    for name in FRAMES:
        frame = load_frame(realsense_dir, name)
        t0 = time.perf_counter()
        loc = localize(frame, settings)
        dt = time.perf_counter() - t0
        s = score(loc, ann[name], name)
        s.seconds = dt
        scores.append(s)
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            write_overlay(loc, out_dir / f"real_{name}.png")
    return scores


def synthetic(out_dir: Path | None, settings: LocalizationSettings) -> None:
    """The nine catalog parts at 400 mm (tests/perception/synth.py), level and tilted 3°, raw
    and through the paper's librealsense filter chain: count and worst errors."""
    from covillm.camera.software import SoftwareDepthCamera
    from covillm.perception.capture import capture
    from covillm.perception.denoise import FilterChain
    from tests.perception.synth import burst, make_scene

    print()
    print(f"{'synthetic':<20} {'found':>5} {'extra':>5} {'max px err':>10} {'max base err mm':>15}")
    for tilt in (0.0, 3.0):
        scene = make_scene(tilt_deg=tilt, seed=int(tilt))
        with SoftwareDepthCamera(scene.frame.intrinsics, burst(scene, 8, seed=7)) as camera:
            filtered = capture(
                camera, FilterChain.from_settings(), 8, T_base_flange=scene.frame.T_base_flange
            )
        for kind, frame in (("raw", scene.frame), ("filtered", filtered)):
            loc = localize(frame, settings, scene.T_flange_camera)
            det = np.array([d.pixel for d in loc.detections])
            dist = np.linalg.norm(scene.truth_pixels[:, None] - det[None], axis=2)
            near = dist.argmin(axis=1)
            px = dist[np.arange(len(near)), near].max()
            base = np.array([loc.detections[k].base_m for k in near])
            mm = 1000 * np.linalg.norm(base - scene.truth_base, axis=1).max()
            found = len(set(near.tolist()))
            extra = len(loc.detections) - found
            label = f"tilt {tilt:.0f} deg {kind}"
            print(f"{label:<20} {f'{found}/9':>5} {extra:>5} {px:>10.2f} {mm:>15.2f}")
            if out_dir is not None and tilt > 0 and kind == "filtered":
                write_overlay(loc, out_dir / "synthetic_catalog.png")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    args = parser.parse_args()
    scores = run(args.shared / "data" / "realsense", args.out, LocalizationSettings())
    head = (
        f"{'frame':<11} {'found/counted':>13} {'separate':>8} {'merged':>6} {'missed':>6} "
        f"{'false':>5} {'splits':>6} {'dets':>4} {'time s':>6}  target"
    )
    print(head)
    print("-" * len(head))
    for s in scores:
        found = len(s.separate) + len(s.merged)
        print(
            f"{s.name:<11} {f'{found}/{s.counted}':>13} {len(s.separate):>8} {len(s.merged):>6} "
            f"{len(s.missed):>6} {len(s.false):>5} {s.splits:>6} {s.detections:>4} "
            f"{s.seconds:>6.2f}  {'pass' if s.passed else 'FAIL'}"
        )
        if s.missed:
            print(f"{'':<11} missed: {', '.join(s.missed)}")
        if s.merged:
            print(f"{'':<11} merged with a touching object: {', '.join(s.merged)}")
        if s.false:
            print(f"{'':<11} false detection ids: {s.false}")
    found = sum(len(s.separate) + len(s.merged) for s in scores)
    counted = sum(s.counted for s in scores)
    print(f"total found {found}/{counted} ({found / counted:.0%}), "
          f"false {sum(len(s.false) for s in scores)}")
    synthetic(args.out, LocalizationSettings())


if __name__ == "__main__":
    main()
