"""Localization (Algorithm 1, steps 2–3) and Eye2Hand on one filtered depth frame.

    valid   = ROI ∧ (d_min < D < d_max)                          (mask.valid_mask_raw)
    surface = mode d_s | table plane (+ bin walls, + bowl)        (surface.fit_surface)
    M_b     = valid ∧ height > h_m, opened                        (mask.binary_mask)
    supports: large flat regions; heights from them, rims removed (supports.find_supports)
    pieces  = M_b split at depth steps, edge background dropped   (steps.split_at_steps,
                                                                   mask.drop_border_regions)
    touching parts separated by shape (watershed)                 (separate.separate_touching)
    parts   = contours through the area / aspect gates, centroid  (extract.extract_objects)
    p_base  = T_base_flange · T_flange_camera · deproject(u, v, z)    (geometry.pixel_to_base)

With ``surface="mode"``, ``step_split_m=0``, ``border_max_fraction=1``, ``centroid="contour"``,
``supports=false``, ``shape_split=false``
this is exactly the paper's Algorithm 1. Ids count from 1 in reading order across the image: by
the centroid's column ``u``, then its row ``v`` (left to right as the operator looks at the
overlay). ``base_m`` is filled only when the frame carries the flange pose and the caller gives
the camera's pose on the flange.

Every step reads the raw uint16 image with its scale (the range test, the histogram, the heights,
the depth steps), and ``D`` in metres is formed only in the crops where it is read, bit for bit
as on the whole image in metres.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.camera.base import DepthFrame
from covillm.config import LocalizationSettings
from covillm.geometry.eye2hand import pixel_to_base
from covillm.geometry.transforms import as_T
from covillm.perception.detections import (
    Detection,
    DetectionsFile,
    FrameInfo,
    SupportInfo,
    write_detections,
)
from covillm.perception.errors import PerceptionError
from covillm.perception.extract import ObjectRegion, area_scale, contour_mask, extract_objects
from covillm.perception.histogram import histogram_mode_raw
from covillm.perception.mask import (
    binary_mask,
    drop_border_regions,
    outer_contours,
    roi_box,
    valid_mask_raw,
)
from covillm.perception.separate import separate_touching
from covillm.perception.steps import split_at_steps
from covillm.perception.supports import Support, find_supports
from covillm.perception.surface import Surface, fit_surface

_PLANE_MODE_STEP = 4
"""With the plane surface, ``d_s`` is the histogram mode of every 4th row and column."""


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
    """Top of the object above the surface, or above the support it lies on (m)."""
    support: int | None = None
    """Id of the support it lies on (None: the table)."""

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
            support_id=self.support,
        )


@dataclass(frozen=True)
class Localization:
    """Everything one call of :func:`localize` found, and what it was found on."""

    frame: DepthFrame
    detections: list[DetectionResult]
    surface_depth_m: float
    """``d_s``, the histogram mode of the valid depths (m); with the plane surface, of those on
    every 4th row and column."""
    surface: Surface
    mask: NDArray[np.uint8]
    """``M_b`` after the opening (0/255)."""
    height_m: NDArray[np.floating]
    """Height of every pixel above the surface (m); NaN where the depth is invalid (float32 with
    the plane surface, float64 with the paper's mode); inside a support's footprint, above the
    support."""
    supports: list[Support] = field(default_factory=list)
    """Raised supports (platforms, trays) found; never detections."""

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
            supports=[support_info(s) for s in self.supports],
        )


def _check_T(T: NDArray[np.float64] | None, name: str) -> NDArray[np.float64] | None:
    """``T`` validated by :func:`as_T` (a :class:`PerceptionError` if it is no rigid 4x4
    transform)."""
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
    ``surface``, ``height``, ``mask``, ``supports``, ``split``, ``border``, ``shape``,
    ``extract``, ``eye2hand``).
    """
    stage = _Stages(timings)
    T_base_flange = _check_T(frame.T_base_flange, "T_base_flange")
    T_flange_camera = _check_T(T_flange_camera, "T_flange_camera")
    intr = frame.intrinsics
    # Everything runs on the raw uint16 image with its scale: the range test and the histogram
    # exactly as on the depth in metres, and D = raw·scale (float64) only where it is read.
    raw, scale = frame.depth, intr.depth_scale
    roi = roi_box((raw.shape[0], raw.shape[1]), settings)
    valid = valid_mask_raw(raw, scale, settings)
    n_valid = int(cv2.countNonZero(valid.view(np.uint8)))
    stage("valid")
    d_s = _surface_depth(raw, n_valid, roi, scale, settings)
    surface = fit_surface(raw, valid, intr, settings, d_s, scale, n_valid)
    stage("surface")
    above = surface.raw_above(raw, scale, settings.h_m)  # mode: from the raw image
    fused = None if above is not None else (settings.h_m, np.empty(raw.shape[:2], np.uint8))
    # NaN where invalid; planes: height > h_m as well, band by band while it is in the cache
    height = surface.height_m(raw, intr, scale, valid, fused)
    stage("height")
    focal = float(np.sqrt(intr.fx * intr.fy))
    if fused is not None:
        regions = binary_mask(height, valid, settings, focal, fused[1], above_valid=True)
    else:
        regions = binary_mask(height, valid, settings, focal, above, nan_marked=True)
    outlines = outer_contours(regions)  # shared: the mask is mostly left as it is
    stage("mask")
    found_supports = find_supports(
        regions, outlines, raw, valid, height, intr, surface, settings, scale, in_place=True
    )
    regions, outlines = found_supports.mask, found_supports.outlines
    stage("supports")
    marker_min = settings.split_min_px * area_scale(intr, settings)
    pieces = split_at_steps(
        regions, raw, valid, settings, focal, marker_min, height, scale, outlines
    )
    stage("split")
    mask = drop_border_regions(pieces, regions, height, roi, settings, outlines)
    stage("border")
    same = outlines if mask is regions else None
    mask, same = separate_touching(mask, height, settings, area_scale(intr, settings), same)
    stage("shape")
    found = extract_objects(mask, raw, valid, height, intr, settings, roi, scale, same)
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
    detections = [
        _result(k + 1, r, b, found_supports.support_at(r.pixel))
        for k, (r, b) in enumerate(zip(found, bases, strict=True))
    ]
    stage("eye2hand")
    return Localization(
        frame=frame,
        detections=detections,
        surface_depth_m=surface.depth_m,
        surface=surface,
        mask=mask,
        height_m=height,
        supports=found_supports.supports,
    )


def support_info(s: Support) -> SupportInfo:
    """A support as ``detections.json`` lists it."""
    return SupportInfo(
        id=s.id,
        kind=s.kind,
        pixel=s.pixel,
        bbox_px=s.bbox_px,
        area_m2=s.area_m2,
        height_m=s.height_m,
        tilt_deg=float(np.degrees(s.tilt_rad)),
        plane=(*s.normal, s.offset),
    )


def _surface_depth(
    raw: NDArray[np.uint16],
    n_valid: int,
    roi: tuple[int, int, int, int],
    scale: float,
    settings: LocalizationSettings,
) -> float:
    """``d_s``: the histogram mode of the valid depths. For the paper's ``mode`` surface it is
    the surface itself and is taken over every valid pixel; for the ``plane`` it only centres
    the band RANSAC seeds from, and is taken on every ``_PLANE_MODE_STEP``-th row and column."""
    x0, y0, x1, y1 = roi
    if settings.surface == "mode":
        # valid = ROI ∧ range: n_valid is the count the histogram would make first
        return histogram_mode_raw(raw[y0:y1, x0:x1], scale, settings, total=n_valid)
    s = _PLANE_MODE_STEP
    try:
        return histogram_mode_raw(raw[y0 + s // 2 : y1 : s, x0 + s // 2 : x1 : s], scale, settings)
    except PerceptionError:  # the grid missed every valid pixel: take them all
        return histogram_mode_raw(raw[y0:y1, x0:x1], scale, settings, total=n_valid)


def _result(
    id_: int, r: ObjectRegion, base: tuple[float, float, float] | None, support: int | None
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
        support=support,
    )


def save_localization(
    loc: Localization, out_dir: str | Path, colour: NDArray[np.uint8] | None = None,
    data: DetectionsFile | None = None,
) -> tuple[Path, Path]:
    """Write ``out_dir/detections.json`` and ``out_dir/overlay.png`` (drawn on ``colour``, RGB
    aligned to depth, when given); return both paths. ``data``, the file to write (e.g. with the
    memory's suggestions), is ``loc.to_file()`` unless given; its suggestions are drawn on the
    overlay."""
    from covillm.perception.overlay import write_overlay

    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PerceptionError(f"cannot create output folder {out}: {exc}") from exc
    data = loc.to_file() if data is None else data
    json_path = write_detections(data, out / "detections.json")
    guesses = {
        d.id: f"{d.suggestion.name} {d.suggestion.confidence:.2f}"
        for d in data.detections
        if d.suggestion is not None
    }
    png_path = write_overlay(loc, out / "overlay.png", colour, guesses)
    return json_path, png_path
