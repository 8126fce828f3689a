"""The calibrated match model: pixel-scaled spread, learned spread, χ² acceptance, open set."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from covillm.memory import match
from covillm.memory.signature import Signature


def _sig(side_m: float, height_m: float, pixel_m: float = 0.0009, radial: float = 0.05,
         circ: float = 0.9, hu0: float = 0.79) -> Signature:
    area = math.pi / 4 * side_m**2
    return Signature(area, side_m, side_m, height_m, circ, 1.0, (hu0, 4, 6, 6, 12, 8, 12),
                     radial=radial, pixel_m=pixel_m)


def _grown(sig: Signature, px: float) -> Signature:
    """``sig`` with its outline ``px`` pixels wider all round (area and sides)."""
    d = 2 * px * sig.pixel_m
    k = (sig.length_m + d) / sig.length_m
    return replace(sig, area_m2=sig.area_m2 * k * k, length_m=sig.length_m + d,
                   width_m=sig.width_m + d)


def test_the_same_pixel_error_costs_the_same_on_any_size() -> None:
    small, big = _sig(0.008, 0.05), _sig(0.062, 0.02)
    d_small = match.models([("p", small)])[0].distance(_grown(small, 0.25))[0]
    d_big = match.models([("g", big)])[0].distance(_grown(big, 0.25))[0]
    assert d_small == pytest.approx(d_big, rel=0.3)
    assert match.confidences(_grown(small, 0.25), match.models([("p", small)]))["p"] > 0.5


def test_the_same_relative_error_is_noise_on_a_pin_and_a_mismatch_on_a_gear() -> None:
    small, big = _sig(0.008, 0.05), _sig(0.062, 0.02)
    grow = 0.05  # sides 10 % longer: under a pixel on the pin, 7 pixels on the gear
    pin = match.confidences(_grown(small, grow * small.length_m / small.pixel_m),
                            match.models([("p", small)]))["p"]
    gear = match.confidences(_grown(big, grow * big.length_m / big.pixel_m),
                             match.models([("g", big)]))["g"]
    assert pin > 0.5 and gear < 1e-6


def test_the_pixel_size_sets_the_spread() -> None:
    a = _sig(0.016, 0.05, pixel_m=0.0009)
    coarse = replace(a, pixel_m=0.0018)  # the same part seen with half the pixels across
    assert coarse.pixels_across == pytest.approx(a.pixels_across / 2)
    off = dict(radial=0.09)
    d_fine, _ = match.models([("p", a)])[0].distance(replace(a, **off))
    d_coarse, _ = match.models([("p", coarse)])[0].distance(replace(coarse, **off))
    assert d_coarse == pytest.approx(d_fine / 4, rel=1e-6)


def test_spread_is_learned_from_the_remembered_views() -> None:
    base = _sig(0.012, 0.05)
    once = match.NameModel.fit("p", [base])
    assert np.allclose(once.cov, match.ROUND_COV)
    views = [replace(base, circularity=base.circularity + dc) for dc in (-0.06, 0.06) * 5]
    many = match.NameModel.fit("p", views)
    assert many.cov[1, 1] > 2 * once.cov[1, 1]  # circularity scatters: its spread widens
    probe = replace(base, circularity=base.circularity - 0.12)
    assert many.distance(probe)[0] < once.distance(probe)[0]


def test_angular_parts_get_the_angular_prior() -> None:
    rect = _sig(0.008, 0.05, radial=0.13)
    assert np.allclose(match.NameModel.fit("r", [rect]).cov, match.ANGULAR_COV)
    assert np.allclose(match.prior_cov(math.nan), match.ROUND_COV)


def test_a_lone_name_is_at_one_half_on_the_acceptance_edge() -> None:
    ref = _sig(0.012, 0.05)
    names = match.models([("p", ref)])
    d2, k = names[0].distance(replace(ref, height_m=0.053))
    c = match.confidences(replace(ref, height_m=0.053), names)["p"]
    T = match.threshold(k)
    assert c == pytest.approx(1 / (1 + math.exp(-(T - d2) / 2)))
    far = replace(ref, height_m=0.02)  # 30 mm lower: another part
    assert match.confidences(far, names)["p"] < 1e-6


def test_two_names_alike_share_the_confidence_and_neither_passes() -> None:
    a = _sig(0.012, 0.05)
    b = replace(a, radial=a.radial + 1e-4)
    got = match.confidences(a, match.models([("a", a), ("b", b)]))
    assert got["a"] < 0.51 and got["b"] < 0.51  # a margin of nothing: no suggestion


def test_a_feature_nobody_recorded_is_left_out() -> None:
    ref = replace(_sig(0.012, 0.05), radial=math.nan)
    model = match.models([("p", ref)])[0]
    _, k = model.distance(_sig(0.012, 0.05))
    assert k == len(match.FEATURES)  # four outline features and the height
    assert match.pooled_cov([[ref, ref]]).shape == (5, 5)
