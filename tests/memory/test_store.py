"""The memory store: remember, suggest (unique, with a confidence), forget, export."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from covillm.memory.signature import Signature
from covillm.memory.store import ComponentMemory, confidence

GEAR = Signature(3.3e-4, 0.022, 0.022, 0.020, 0.93, 1.0, (0.65, 3.0, 5, 5, 10, 7, 10),
                 radial=0.03, pixel_m=0.00099)
PIN = Signature(5.0e-5, 0.008, 0.008, 0.050, 0.90, 1.0, (0.80, 4.0, 6, 6, 12, 8, 12),
                radial=0.07, pixel_m=0.00091)


def test_confidence_is_near_one_for_the_same_and_falls_with_size() -> None:
    assert confidence(GEAR, GEAR) > 0.99
    bigger = replace(GEAR, length_m=0.042, width_m=0.042, area_m2=1.2e-3)
    assert confidence(GEAR, bigger) < 1e-6
    assert confidence(GEAR, replace(GEAR, length_m=0.0225)) > 0.9


def test_suggest_is_unique_and_thresholded(tmp_path) -> None:
    m = ComponentMemory(tmp_path / "memory.sqlite")
    assert m.suggest({1: GEAR}) == {}
    m.remember("small gear", GEAR, "run-a")
    m.remember("small circular pin", PIN, "run-a")
    medium = replace(GEAR, length_m=0.042, width_m=0.042, area_m2=1.2e-3)
    got = m.suggest({1: medium, 2: GEAR, 3: PIN, 4: replace(PIN, height_m=0.02)})
    assert got[2][0] == "small gear" and 1 not in got  # a medium gear is nothing remembered
    assert got[3][0] == "small circular pin"
    assert 4 not in got  # a pin 20 mm tall is nothing remembered


def test_a_name_two_detections_accept_goes_to_neither(tmp_path) -> None:
    m = ComponentMemory(tmp_path / "memory.sqlite")
    m.remember("small gear", GEAR)
    got = m.suggest({1: GEAR, 2: replace(GEAR, area_m2=3.32e-4), 3: PIN})
    assert got == {}  # two detections look like the one small gear remembered: no guess
    assert m.suggest({1: GEAR, 3: PIN}) == {1: ("small gear", pytest.approx(1.0, abs=0.01))}


def test_old_entries_without_radial_or_pixel_size_still_match(tmp_path) -> None:
    m = ComponentMemory(tmp_path / "memory.sqlite")
    old = {k: v for k, v in GEAR.to_dict().items() if k not in ("radial", "pixel_m")}
    m.remember("small gear", Signature.from_dict(old))
    assert m.suggest({1: GEAR})[1][0] == "small gear"


def test_forget_and_export(tmp_path) -> None:
    m = ComponentMemory.beside(tmp_path)
    m.remember("small gear", GEAR)
    m.remember("small gear", GEAR)
    m.remember("small circular pin", PIN)
    assert m.names() == ["small circular pin", "small gear"]
    out = json.loads(m.export(tmp_path / "out.json").read_text())
    assert len(out["components"]) == 3
    assert Signature.from_dict(out["components"][0]["signature"]) == GEAR
    assert m.forget("small gear") == 2
    assert m.names() == ["small circular pin"]
    assert m.forget() == 1 and m.entries() == []
