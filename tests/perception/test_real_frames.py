"""Localization on real RealSense frames (1280x720, tilted tables, a bin, an oblique view).

The objects a person counts are boxed by hand in ``data/real_frames.json`` (see its ``about``).
Targets: every object found (touching objects may merge, nothing else), no detection on bare
table. The frames are single frames, so no filters: the default settings run on the depth as is.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from bench.real_frames import FRAMES, load_annotation, load_frame, score
from covillm.config import LocalizationSettings
from covillm.perception.localize import localize

ANNOTATION = load_annotation()


def test_the_annotation_is_consistent() -> None:
    assert set(ANNOTATION) == set(FRAMES)
    for ann in ANNOTATION.values():
        for group in ann["touching"]:
            assert set(group) <= set(ann["objects"])
        for boxes in ann["objects"].values():
            for x0, y0, x1, y1 in boxes:
                assert 0 <= x0 < x1 <= 1280 and 0 <= y0 < y1 <= 720


@pytest.mark.parametrize("name", FRAMES)
def test_real_frame_objects_are_found_without_false_detections(
    name: str, shared_dir: Path
) -> None:
    frame = load_frame(shared_dir / "data" / "realsense", name)
    assert frame.depth.shape == (720, 1280)
    loc = localize(frame, LocalizationSettings())
    result = score(loc, ANNOTATION[name], name)
    assert result.missed == [], result
    assert result.false == [], result
    touching = {n for group in ANNOTATION[name]["touching"] for n in group}
    assert set(ANNOTATION[name]["objects"]) - touching <= set(result.separate)


def test_a_detection_on_bare_table_would_count_as_false(shared_dir: Path) -> None:
    frame = load_frame(shared_dir / "data" / "realsense", "tabletop01")
    loc = localize(frame, LocalizationSettings())
    fake = {"objects": {"only the box": [[325, 135, 858, 305]]}, "touching": [], "ignore": []}
    result = score(loc, fake)
    assert result.separate == ["only the box"] and len(result.false) == len(loc.detections) - 1
