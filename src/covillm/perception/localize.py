"""Localization (Algorithm 1, steps 2–3) and Eye2Hand on one filtered depth frame.

    valid   = ROI ∧ (d_min < D < d_max)                          (mask.valid_mask_raw)
    surface = mode d_s | table plane (+ bin walls, + bowl)        (surface.fit_surface)
    M_b     = valid ∧ height > h_m, opened                        (mask.binary_mask)
    pieces  = M_b split at depth steps, edge background dropped   (mask.split_at_steps,
                                                                   mask.drop_border_regions)
    parts   = contours through the area / aspect gates, centroid  (extract.extract_objects)
    p_base  = T_base_flange · T_flange_camera · deproject(u, v, z)    (geometry.pixel_to_base)

With ``surface="mode"``, ``step_split_m=0``, ``border_max_fraction=1``, ``centroid="contour"``
this is exactly the paper's Algorithm 1. Ids count from 1 in reading order across the image: by
the centroid's column ``u``, then its row ``v`` (left to right as the operator looks at the
overlay). ``base_m`` is filled only when the frame carries the flange pose and the caller gives
the camera's pose on the flange.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from covillm.camera.base import DepthFrame
from covillm.config import LocalizationSettings
from covillm.geometry.eye2hand import pixel_to_base
from covillm.geometry.transforms import as_T
from covillm.perception.detections import Detection, DetectionsFile, FrameInfo, write_detections
from covillm.perception.errors import PerceptionError
from covillm.perception.extract import ObjectRegion, area_scale, contour_mask, extract_objects
from covillm.perception.mask import (
    binary_mask,
    drop_border_regions,
    roi_box,
    split_at_steps,
    valid_mask_raw,
)
from covillm.perception.surface import Surface, fit_surface, histogram_mode_raw


@dataclass(frozen=True)
class DetectionResult:
    """One localized object: the contract's fields plus its outline (and so its mask)."""

    id: int
    pixel: tuple[float, float]
    depth_m: float
    area_px: float
    bbox_px: tuple[int, int]
    base_m: tuple[float, float, float] | None
    contour: NDArray[np.int32]
    height_m: float
    """Top of the object above the surface (m)."""

    def mask(self, shape: tuple[int, int]) -> NDArray[np.bool_]:
        """``M_obj``, the filled contour, as a boolean image of ``shape``."""
        return contour_mask(self.contour, shape)

    def to_detection(self) -> Detection:
        return Detection(
            id=self.id,
            pixel=self.pixel,
            depth_m=self.depth_m,
            area_px=self.area_px,
            bbox_px=self.bbox_px,
            base_m=self.base_m,
        )


@dataclass(frozen=True)
class Localization:
    """Everything one call of :func:`localize` found, and what it was found on."""

    frame: DepthFrame
    detections: list[DetectionResult]
    surface_depth_m: float
    """``d_s``, the histogram mode of the valid depths (m)."""
    surface: Surface
    mask: NDArray[np.uint8]
    """``M_b`` after the opening (0/255)."""
    height_m: NDArray[np.floating]
    """Height of every pixel above the surface (m); NaN where the depth is invalid (float32 with
    the plane surface, float64 with the paper's mode)."""

    def to_file(self) -> DetectionsFile:
        T = self.frame.T_base_flange
        return DetectionsFile(
            frame=FrameInfo(
                intrinsics=self.frame.intrinsics,
                depth_scale=self.frame.intrinsics.depth_scale,
                surface_depth_m=self.surface_depth_m,
                T_base_flange=None if T is None else np.asarray(T, dtype=float).tolist(),
            ),
            detections=[d.to_detection() for d in self.detections],
        )


def _check_T(T: NDArray[np.float64] | None, name: str) -> NDArray[np.float64] | None:
    if T is None:
        return None
    try:
        return as_T(T, name)
    except ValueError as exc:
        raise PerceptionError(str(exc)) from exc


class _Stages:
    """Wall-clock time of each step into ``timings`` (seconds, added up), when one is given."""

    def __init__(self, timings: dict[str, float] | None) -> None:
        self.timings = timings
        self.t = time.perf_counter() if timings is not None else 0.0

    def __call__(self, name: str) -> None:
        if self.timings is not None:
            t = time.perf_counter()
            self.timings[name] = self.timings.get(name, 0.0) + t - self.t
            self.t = t


def localize(
    frame: DepthFrame,
    settings: LocalizationSettings,
    T_flange_camera: NDArray[np.float64] | None = None,
    timings: dict[str, float] | None = None,
) -> Localization:
    """Find the parts in ``frame`` and, given the hand-eye pose, their base-frame positions.

    ``timings``, if given, gets the seconds spent in each step added to it (keys ``valid``,
    ``surface``, ``height``, ``mask``, ``split``, ``border``, ``extract``, ``eye2hand``).
    """
    stage = _Stages(timings)
    T_base_flange = _check_T(frame.T_base_flange, "T_base_flange")
    T_flange_camera = _check_T(T_flange_camera, "T_flange_camera")
    intr = frame.intrinsics
    # The range test and the histogram run on the raw uint16 image (exactly what they give on
    # the depth in metres, at a quarter of the memory traffic); D in metres is one pass.
    depth_m = np.multiply(frame.depth, intr.depth_scale, dtype=np.float64)
    roi = roi_box((depth_m.shape[0], depth_m.shape[1]), settings)
    valid = valid_mask_raw(frame.depth, intr.depth_scale, settings)
    stage("valid")
    x0, y0, x1, y1 = roi
    d_s = histogram_mode_raw(frame.depth[y0:y1, x0:x1], intr.depth_scale, settings)
    surface = fit_surface(depth_m, valid, intr, settings, d_s)
    stage("surface")
    if surface.kind == "plane":  # float32 heights straight from the raw image
        height = surface.height_m(frame.depth, intr, intr.depth_scale)
    else:
        height = surface.height_m(depth_m, intr)
    stage("height")
    focal = float(np.sqrt(intr.fx * intr.fy))
    regions = binary_mask(height, valid, settings, focal)
    stage("mask")
    marker_min = settings.split_min_px * area_scale(intr, settings)
    pieces = split_at_steps(regions, depth_m, valid, settings, focal, marker_min, height)
    stage("split")
    mask = drop_border_regions(pieces, regions, height, roi, settings)
    stage("border")
    found = extract_objects(mask, depth_m, valid, height, intr, settings, roi)
    found.sort(key=lambda r: (r.pixel[0], r.pixel[1]))
    stage("extract")

    bases: list[tuple[float, float, float] | None] = [None] * len(found)
    if found and T_base_flange is not None and T_flange_camera is not None:
        p = pixel_to_base(
            intr,
            [r.pixel for r in found],
            [r.depth_m for r in found],
            T_base_flange,
            T_flange_camera,
        )
        bases = [(float(x), float(y), float(z)) for x, y, z in p]
    detections = [_result(k + 1, r, b) for k, (r, b) in enumerate(zip(found, bases, strict=True))]
    stage("eye2hand")
    np.copyto(height, np.nan, where=~valid)  # height is ours: no copy needed
    stage("height")
    return Localization(
        frame=frame,
        detections=detections,
        surface_depth_m=surface.depth_m,
        surface=surface,
        mask=mask,
        height_m=height,
    )


def _result(
    id_: int, r: ObjectRegion, base: tuple[float, float, float] | None
) -> DetectionResult:
    return DetectionResult(
        id=id_,
        pixel=r.pixel,
        depth_m=r.depth_m,
        area_px=r.area_px,
        bbox_px=(r.bbox[2], r.bbox[3]),
        base_m=base,
        contour=r.contour,
        height_m=r.height_m,
    )


def save_localization(loc: Localization, out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``out_dir/detections.json`` and ``out_dir/overlay.png``; return both paths."""
    from covillm.perception.overlay import write_overlay

    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PerceptionError(f"cannot create output folder {out}: {exc}") from exc
    json_path = write_detections(loc.to_file(), out / "detections.json")
    png_path = write_overlay(loc, out / "overlay.png")
    return json_path, png_path
