"""Camera-height study: row order, success rule, valid ranges, CSV."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from covillm.catalog import load_catalog
from covillm.errors import InputError
from covillm.studies.camera_height import (
    Trial,
    _evaluate,
    ordered_parts,
    run_study,
    success_table,
    valid_range,
    write_csv,
)


def test_rows_by_category_then_larger_to_smaller() -> None:
    names = [p.name for p in ordered_parts()]
    assert names[:3] == ["big gear", "medium gear", "small gear"]
    assert names[3:6] == ["big circular pin", "medium circular pin", "small circular pin"]
    assert names[6:] == ["big rectangular pin", "medium rectangular pin", "small rectangular pin"]
    assert [p.name for p in ordered_parts(["small cog", "large gear"])] == [
        "big gear",
        "small gear",
    ]
    with pytest.raises(InputError, match="unknown part"):
        ordered_parts(["washer"])


def _trial(bases: list[tuple[float, float, float] | None]) -> Trial:
    part = load_catalog().get("big gear")
    truth = np.array([0.4, 0.2, 0.02])
    return _evaluate(part, 0.4, 0, truth, bases, tol_m=0.003, match_radius_m=0.015)


def test_success_needs_one_accurate_detection() -> None:
    assert _trial([(0.401, 0.2, 0.021)]).success
    off = _trial([(0.405, 0.2, 0.02)])
    assert off.found and not off.success and off.reason == "position off"
    extra = _trial([(0.4, 0.2, 0.02), (0.3, 0.1, 0.01)])
    assert extra.found and extra.false_detections == 1 and not extra.success
    miss = _trial([(0.45, 0.2, 0.02)])
    assert not miss.found and miss.false_detections == 1
    none = _trial([])
    assert none.reason == "nothing detected" and not none.success


def test_valid_range_is_the_longest_passing_run() -> None:
    assert valid_range({200.0: 0.0, 250.0: 1.0, 300.0: 1.0, 350.0: 0.5, 400.0: 1.0}) == (
        250.0,
        300.0,
    )
    assert valid_range({200.0: 0.0, 250.0: 0.5}) is None


def test_csv_and_table(tmp_path: Path) -> None:
    trials = [_trial([(0.4, 0.2, 0.02)]), _trial([])]
    path = write_csv(trials, tmp_path / "t.csv")
    rows = list(csv.DictReader(path.open()))
    assert [r["success"] for r in rows] == ["True", "False"]
    assert success_table(trials) == {"big gear": {400.0: 0.5}}


def test_bad_heights_are_refused() -> None:
    with pytest.raises(InputError, match="heights"):
        run_study(heights_m=[5.0], parts=["big gear"])
    with pytest.raises(InputError, match="at least one"):
        run_study(heights_m=[], parts=["big gear"])
