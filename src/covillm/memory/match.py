"""A calibrated match model: how likely a measured signature is each remembered part.

Features of a signature (:class:`~covillm.memory.signature.Signature`):

    x = (ln area, circularity, radial, fill = area / (L·W), hu₀)      (shape and size)
    h = height above the support                                       (depth)

**Measurement noise shrinks with the pixels a part covers.** The top face is a binary mask of
``a = √area / s`` pixels across (``s``: metres per pixel at the part's depth, from the
intrinsics). A one-pixel error on its outline moves ``ln area`` by about ``4/a`` and the shape
numbers by ``O(1/a)``, so the features' covariance is modelled as ``Σ / a²`` with ``Σ`` in
pixel units: an 8 mm pin (9 px across) gets seven times the spread of a 62 mm gear. The height
comes from the depth, not the outline: ``σ_h`` (:data:`HEIGHT_SIGMA_M`) is fixed.

**Σ is learned from the remembered observations.** For a name with entries ``x_i`` (pixels
across ``a_i``), ``n`` of them,

    S   = Σ_i (a_i (x_i − x̄)) (a_i (x_i − x̄))ᵀ
    Σ_n = (ν₀ Σ₀(r̄) + S) / (ν₀ + n − 1)         (Σ₀: :func:`prior_cov`, ν₀ = :data:`PRIOR_WEIGHT`)

so a name seen once gets the prior, and a name whose views scatter widens its own acceptance
as it is seen more. The prior itself depends on the shape (``r̄``, the name's mean ``radial``):
a rectangle's outline depends on its angle to the pixel grid, a disc's does not.

**Distance and acceptance.** Against the name's mean ``x̄`` (uncertain by ``Σ_n / (n ā²)``),

    C  = Σ_n (1/a² + 1/(n ā²)),   d² = (x − x̄)ᵀ C⁻¹ (x − x̄) + (h − h̄)² / (σ_h² (1 + 1/n))

is χ²-distributed with ``k`` degrees of freedom (the features both sides measured) when the
part is that name. ``T = χ²_k(p)`` with ``p`` = :data:`ACCEPT_P`.

**Confidence, with open-set rejection and a margin.** Each name ``m`` weighs ``e^{−d²_m/2}``,
and "a part never named" weighs ``e^{−T/2}`` (as likely as a name at the acceptance edge):

    confidence(m) = e^{−d²_m/2} / (Σ_j e^{−d²_j/2} + e^{−T/2})

A lone name is at 0.5 exactly at ``d² = T``; a second name close by takes its share, so two
remembered parts that look alike both fall below 0.5 (no suggestion rather than a guess).
The covariances, ``ν₀`` and ``p`` were fitted on twin seeds 1100–1119 and checked on 1200–1219
(``python bench/memory.py --calibrate``), never on the seeds the bench reports.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2

from covillm.memory.signature import Signature

FEATURES = ("ln_area", "circularity", "radial", "fill", "hu0")
"""The outline features, in the order of the covariances."""

ROUND_COV = np.array([
    [0.1373, -0.0343, 0.0076, 0.0049, 0.0186],
    [-0.0343, 0.1522, -0.0207, 0.0580, 0.0035],
    [0.0076, -0.0207, 0.0093, -0.0030, -0.0006],
    [0.0049, 0.0580, -0.0030, 0.1226, 0.0096],
    [0.0186, 0.0035, -0.0006, 0.0096, 0.0071],
])
"""Pooled within-part covariance of ``a · x`` (pixel units) of the round parts (mean ``radial``
below :data:`CORNER_RADIAL`), twin seeds 1100–1119."""

ANGULAR_COV = np.array([
    [0.3222, 0.0501, -0.0454, -0.0699, 0.0261],
    [0.0501, 0.1077, -0.0478, 0.1092, 0.0268],
    [-0.0454, -0.0478, 0.0406, -0.0476, -0.0224],
    [-0.0699, 0.1092, -0.0476, 0.3967, 0.0226],
    [0.0261, 0.0268, -0.0224, 0.0226, 0.0126],
])
"""The same for the parts with corners (mean ``radial`` at :data:`CORNER_RADIAL` or more)."""

CORNER_RADIAL = 0.1
"""Round below, angular at or above (``radial`` of a disc ≈ 0.04–0.08, of the catalog's
rectangles ≈ 0.12–0.19 on seeds 1100–1119)."""

PRIOR_WEIGHT = 8.0
"""``ν₀``: the prior counts as this many degrees of freedom of remembered spread."""


def prior_cov(radial: float) -> NDArray[np.float64]:
    """``Σ₀(r)``: a rectangle's outline gains and loses pixels with its angle to the pixel grid,
    a disc's does not, so a part whose ``radial`` is :data:`CORNER_RADIAL` or more gets
    :data:`ANGULAR_COV`, any other (or one of unknown ``radial``) :data:`ROUND_COV`."""
    return ANGULAR_COV if math.isfinite(radial) and radial >= CORNER_RADIAL else ROUND_COV


HEIGHT_SIGMA_M = 0.002
"""``σ_h``: the D435's depth noise on a part's top at the scan pose (≈ 1–2 mm at 0.4 m)."""

ACCEPT_P = 0.99
"""``p``: the share of a remembered part's own views that fall inside the acceptance."""


def features(sig: Signature) -> NDArray[np.float64]:
    """``x`` of the module docs (NaN where a signature did not record a feature)."""
    fill = sig.area_m2 / max(sig.length_m * sig.width_m, 1e-12)
    return np.array([
        math.log(max(sig.area_m2, 1e-12)), sig.circularity, sig.radial, fill, sig.hu[0],
    ], dtype=float)


def scaled_scatter(sigs: Sequence[Signature]) -> tuple[NDArray[np.float64], int]:
    """``S`` of the module docs and its degrees of freedom ``n − 1`` (NaN features as 0)."""
    if len(sigs) < 2:
        return np.zeros((len(FEATURES), len(FEATURES))), 0
    X = np.array([features(s) for s in sigs])
    a = np.array([s.pixels_across for s in sigs])
    with warnings.catch_warnings():  # a feature no entry recorded: no scatter
        warnings.simplefilter("ignore", RuntimeWarning)
        R = np.nan_to_num((X - np.nanmean(X, axis=0)) * a[:, None])
    return R.T @ R, len(sigs) - 1


def pooled_cov(groups: Iterable[Sequence[Signature]]) -> NDArray[np.float64]:
    """Pooled ``Σ`` over groups of views of one part each (how the priors are fitted)."""
    total = np.zeros((len(FEATURES), len(FEATURES)))
    dof = 0
    for g in groups:
        S, k = scaled_scatter(g)
        total += S
        dof += k
    if dof == 0:
        raise ValueError("need at least one part seen twice")
    return total / dof


@dataclass(frozen=True)
class NameModel:
    """One remembered name: its mean features, spread, height and count."""

    name: str
    mean: NDArray[np.float64]
    cov: NDArray[np.float64]
    across: float
    height_m: float
    n: int

    @classmethod
    def fit(cls, name: str, sigs: Sequence[Signature]) -> NameModel:
        """``Σ_n`` and ``x̄`` from the name's remembered signatures (module docs)."""
        S, k = scaled_scatter(sigs)
        X = np.array([features(s) for s in sigs])
        with warnings.catch_warnings():  # a feature no entry recorded stays NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = np.nanmean(X, axis=0)
        cov = (PRIOR_WEIGHT * prior_cov(float(mean[2])) + S) / (PRIOR_WEIGHT + k)
        return cls(name, mean, cov, float(np.mean([s.pixels_across for s in sigs])),
                   float(np.mean([s.height_m for s in sigs])), len(sigs))

    def distance(self, sig: Signature) -> tuple[float, int]:
        """``(d², k)`` of ``sig`` against this name (module docs)."""
        x = features(sig)
        use = np.isfinite(x) & np.isfinite(self.mean)
        a = max(sig.pixels_across, 1.0)
        C = self.cov[np.ix_(use, use)] * (1 / a**2 + 1 / (self.n * self.across**2))
        d = (x - self.mean)[use]
        d2 = float(d @ np.linalg.solve(C, d)) if use.any() else 0.0
        dh = (sig.height_m - self.height_m) / (HEIGHT_SIGMA_M * math.sqrt(1 + 1 / self.n))
        return d2 + dh * dh, int(use.sum()) + 1


def models(entries: Iterable[tuple[str, Signature]]) -> list[NameModel]:
    """One :class:`NameModel` per name of ``(name, signature)`` pairs."""
    by: dict[str, list[Signature]] = {}
    for name, sig in entries:
        by.setdefault(name, []).append(sig)
    return [NameModel.fit(n, s) for n, s in sorted(by.items())]


def threshold(k: int, p: float | None = None) -> float:
    """``T = χ²_k(p)`` (``p`` defaults to :data:`ACCEPT_P`)."""
    return float(chi2.ppf(ACCEPT_P if p is None else p, k))


def confidences(sig: Signature, names: Sequence[NameModel], p: float | None = None
                ) -> dict[str, float]:
    """Name → confidence that ``sig`` is that part, against "never named" (module docs);
    ``p`` defaults to :data:`ACCEPT_P`."""
    if not names:
        return {}
    dists = {m.name: m.distance(sig) for m in names}
    k = max(k for _, k in dists.values())
    log_w = {n: -0.5 * d2 for n, (d2, _) in dists.items()}
    log_unknown = -0.5 * threshold(k, p)
    top = max(max(log_w.values()), log_unknown)
    total = sum(math.exp(v - top) for v in log_w.values()) + math.exp(log_unknown - top)
    return {n: math.exp(v - top) / total for n, v in log_w.items()}
