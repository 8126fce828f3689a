"""The histogram mode of the valid depths: the paper's surface depth ``d_s``.

Bins of ``bin_width`` on ``(d_min, d_max)``; :func:`histogram_mode_raw` counts the raw uint16
image and gives the same mode bit for bit as :func:`histogram_mode` on metres (see
:mod:`covillm.perception.surface`).
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np
from numpy.typing import NDArray

from covillm.config import LocalizationSettings
from covillm.perception.errors import PerceptionError

_MODE_PROOF_BINS = 8
"""Histogram bins counted exactly, fullest first, before counting every raw value instead."""
_MODE_BINCOUNT_MAX = 65_536
"""Images of at most this many pixels get their histogram mode from one count of every raw
value (:func:`cv2.calcHist`), summed per bin."""
def histogram_mode(values: NDArray[np.float64], settings: LocalizationSettings) -> float:
    """Centre of the fullest ``bin_width`` bin of ``values`` on ``[d_min, d_max]``."""
    if values.size == 0:
        raise PerceptionError("no valid depth to take the surface histogram of")
    edges = np.arange(settings.d_min, settings.d_max + settings.bin_width, settings.bin_width)
    counts, edges = np.histogram(values, bins=edges)
    k = int(np.argmax(counts))
    return float(0.5 * (edges[k] + edges[k + 1]))


def _first_raw_at_least(value: float, depth_scale: float) -> int:
    """The smallest raw ``r ≥ 0`` with ``r·depth_scale ≥ value`` (may be 65536: none)."""
    r = max(int(value / depth_scale) - 2, 0)
    while r <= 65535 and r * depth_scale < value:
        r += 1
    return r


@lru_cache(maxsize=8)
def _bin_of_raw(
    depth_scale: float, d_min: float, d_max: float, bin_width: float
) -> tuple[int, NDArray[np.intp]]:
    """``(cap, lut)``: ``lut[r]`` is the :func:`histogram_mode` bin of the depth ``r·scale`` for
    every raw ``r ≤ cap``, or the number of bins ``n`` where it is outside ``(d_min, d_max)``;
    ``cap``, the first raw value at or beyond ``d_max`` (or 65535), stands for all above it
    (cached, read-only)."""
    edges = np.arange(d_min, d_max + bin_width, bin_width)
    n = len(edges) - 1
    cap = min(_first_raw_at_least(d_max, depth_scale), 65535)
    values = np.arange(cap + 1) * depth_scale
    k = np.searchsorted(edges, values, side="right") - 1
    k[values == edges[-1]] = n - 1
    keep = (values > d_min) & (values < d_max) & (k >= 0) & (k < n)
    lut = np.where(keep, k, n).astype(np.intp)
    lut.flags.writeable = False
    return cap, lut


def histogram_mode_raw(
    raw: NDArray[np.uint16],
    depth_scale: float,
    settings: LocalizationSettings,
    total: int | None = None,
) -> float:
    """:func:`histogram_mode` of the depths ``raw·depth_scale`` that lie in ``(d_min, d_max)``
    (pass the ROI of a raw image: the valid depths of it), bit for bit.

    Bin ``k`` of the depths, ``e_k ≤ r·scale < e_k+1`` (the last one closed, as
    :func:`numpy.histogram` counts), is a range of raw values, so its exact count is one
    :func:`cv2.inRange` pass. The bins are counted in the order of a 1-in-16 subsample's
    histogram until the fullest one counted holds more than all pixels not yet counted: then
    no other bin can reach it and it is the (first) fullest bin. Without such a proof after a
    few bins, every raw value is counted (:func:`numpy.bincount`). ``total``, the number of
    pixels of ``raw`` in the range, is counted unless given.
    """
    edges = np.arange(settings.d_min, settings.d_max + settings.bin_width, settings.bin_width)
    n = len(edges) - 1
    lo = _first_raw_at_least(np.nextafter(settings.d_min, np.inf), depth_scale)  # > d_min
    hi = _first_raw_at_least(settings.d_max, depth_scale) - 1  # < d_max
    if lo > hi:
        raise PerceptionError("no valid depth to take the surface histogram of")
    if raw.size == 0:
        raise PerceptionError("no valid depth to take the surface histogram of")
    if raw.size <= _MODE_BINCOUNT_MAX:  # small (a subsample): count every raw value at once
        cap, lut = _bin_of_raw(depth_scale, settings.d_min, settings.d_max, settings.bin_width)
        # the count of every raw value 0..cap (those above cap lie beyond d_max: in no bin),
        # then summed per bin through the table: exact integer counts, no per-pixel lookup
        per_value = cv2.calcHist([np.ascontiguousarray(raw)], [0], None, [cap + 1], [0, cap + 1])
        counts = np.bincount(lut, weights=per_value.ravel(), minlength=n + 1)[:n]
        if not counts.any():
            raise PerceptionError("no valid depth to take the surface histogram of")
        m = int(np.argmax(counts))
        return float(0.5 * (edges[m] + edges[m + 1]))
    if total is None:
        total = int(cv2.countNonZero(cv2.inRange(raw, lo, hi)))
    if total == 0:
        raise PerceptionError("no valid depth to take the surface histogram of")

    def bin_counts(per_raw: NDArray[np.int64]) -> NDArray[np.float64]:
        levels = np.flatnonzero(per_raw)
        values = levels * depth_scale
        in_range = (values > settings.d_min) & (values < settings.d_max)
        levels, values = levels[in_range], values[in_range]
        k = np.searchsorted(edges, values, side="right") - 1
        k[values == edges[-1]] = n - 1
        keep = (k >= 0) & (k < n)
        return np.bincount(k[keep], weights=per_raw[levels][keep], minlength=n).astype(float)

    cap = min(hi + 1, 65535)  # raw values above the range all count as hi + 1 (not binned)

    def per_raw(values: NDArray[np.uint16]) -> NDArray[np.int64]:
        return np.bincount(np.minimum(values.ravel(), np.uint16(cap)))

    guess = bin_counts(per_raw(raw[::4, ::4]))
    best_k, best, counted = -1, -1, 0
    for k in np.argsort(-guess, kind="stable")[:_MODE_PROOF_BINS]:
        a = max(_first_raw_at_least(edges[k], depth_scale), lo)
        if k == n - 1:
            b = min(_first_raw_at_least(np.nextafter(edges[k + 1], np.inf), depth_scale), hi + 1)
        else:
            b = min(_first_raw_at_least(edges[k + 1], depth_scale), hi + 1)
        c = cv2.countNonZero(cv2.inRange(raw, a, b - 1)) if a < b else 0
        counted += c
        if c > best or (c == best and k < best_k):
            best_k, best = int(k), c
        if best > total - counted:
            return float(0.5 * (edges[best_k] + edges[best_k + 1]))
    m = int(np.argmax(bin_counts(per_raw(raw))))
    return float(0.5 * (edges[m] + edges[m + 1]))
