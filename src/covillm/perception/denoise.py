"""Algorithm 1, step 1: denoise raw depth with librealsense's own post-processing blocks.

The chain follows Intel's recommended order::

    depth → disparity → spatial → temporal → hole filling → depth

* disparity transform: ``disparity = fx · B · 32 / Z`` (1/32 px). Smoothing in disparity space
  treats near and far pixels alike, since stereo noise is constant in disparity, not depth.
* spatial (domain transform): edge-preserving 1-D smoothing along rows and columns;
  ``alpha`` = weight of the current pixel, ``delta`` = step (disparity units) treated as an edge,
  ``magnitude`` = number of passes, ``hole_fill`` = in-filter hole filling radius (0 = off).
* temporal: per-pixel exponential average over the burst, ``alpha`` = weight of the new frame,
  ``delta`` = step that resets the average, ``persistence`` = how a pixel missing in the current
  frame is kept (3 = valid in 2 of the last 4 frames). It holds history: one chain per stream.
* hole filling: 0 fill from the left neighbour, 1 farthest of the surrounding, 2 nearest.

Each step is a small object with ``process(frame) -> frame`` wrapping the SDK block, so the same
code runs on live, recorded, image and simulated frames.
"""

from __future__ import annotations

from typing import Protocol

import pyrealsense2 as rs

from covillm.config import FilterSettings


class DepthFilter(Protocol):
    """One processing step on a librealsense frame."""

    def process(self, frame: rs.frame) -> rs.frame: ...


class DisparityTransform:
    """Depth (Z16) → disparity (float, 1/32 px) when ``to_disparity``, else back to depth."""

    def __init__(self, to_disparity: bool) -> None:
        self.to_disparity = to_disparity
        self.block = rs.disparity_transform(to_disparity)

    def process(self, frame: rs.frame) -> rs.frame:
        return self.block.process(frame)


class SpatialFilter:
    """Edge-preserving domain-transform smoothing (``rs.spatial_filter``)."""

    def __init__(
        self, alpha: float = 0.5, delta: float = 20.0, magnitude: int = 2, hole_fill: int = 0
    ) -> None:
        self.block = rs.spatial_filter()
        self.block.set_option(rs.option.filter_smooth_alpha, float(alpha))
        self.block.set_option(rs.option.filter_smooth_delta, float(delta))
        self.block.set_option(rs.option.filter_magnitude, float(magnitude))
        self.block.set_option(rs.option.holes_fill, float(hole_fill))

    def process(self, frame: rs.frame) -> rs.frame:
        return self.block.process(frame)


class TemporalFilter:
    """Per-pixel exponential average over successive frames (``rs.temporal_filter``).

    ``s_t = alpha · x_t + (1 − alpha) · s_{t−1}`` unless ``|x_t − s_{t−1}| > delta``.
    :meth:`reset` forgets the history (a new burst from a new pose).
    """

    def __init__(self, alpha: float = 0.4, delta: float = 20.0, persistence: int = 3) -> None:
        self.alpha, self.delta, self.persistence = float(alpha), float(delta), int(persistence)
        self.reset()

    def reset(self) -> None:
        self.block = rs.temporal_filter()
        self.block.set_option(rs.option.filter_smooth_alpha, self.alpha)
        self.block.set_option(rs.option.filter_smooth_delta, self.delta)
        self.block.set_option(rs.option.holes_fill, float(self.persistence))

    def process(self, frame: rs.frame) -> rs.frame:
        return self.block.process(frame)


class HoleFilling:
    """Fill pixels without depth: 0 from the left, 1 farthest around, 2 nearest around."""

    def __init__(self, mode: int = 0) -> None:
        self.mode = int(mode)
        self.block = rs.hole_filling_filter(self.mode)

    def process(self, frame: rs.frame) -> rs.frame:
        return self.block.process(frame)


class FilterChain:
    """Filters applied in order; holds their state (the temporal history) between frames."""

    def __init__(self, filters: list[DepthFilter]) -> None:
        self.filters = list(filters)

    @classmethod
    def from_settings(cls, settings: FilterSettings | None = None) -> FilterChain:
        """The paper's chain from the ``[filters]`` config section (defaults if ``None``)."""
        s = settings or FilterSettings()
        spatial = SpatialFilter(
            s.spatial_alpha, s.spatial_delta, s.spatial_magnitude, s.spatial_hole_fill
        )
        middle: list[DepthFilter] = [
            spatial,
            TemporalFilter(s.temporal_alpha, s.temporal_delta, s.temporal_persistence),
            HoleFilling(s.hole_filling),
        ]
        if not s.disparity:
            return cls(middle)
        return cls([DisparityTransform(True), *middle, DisparityTransform(False)])

    def reset(self) -> None:
        """Forget the history of every stateful filter."""
        for f in self.filters:
            reset = getattr(f, "reset", None)
            if callable(reset):
                reset()

    def process(self, frame: rs.frame) -> rs.depth_frame:
        """Run ``frame`` through every filter; returns the filtered depth frame."""
        for f in self.filters:
            frame = f.process(frame)
        return frame.as_depth_frame()

    def __len__(self) -> int:
        return len(self.filters)
