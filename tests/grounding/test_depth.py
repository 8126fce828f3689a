"""Depth words as image sides (covillm.grounding.depth)."""

from __future__ import annotations

from covillm.grounding.depth import depth_at


def test_depth_phrases_are_sides_or_relations() -> None:
    assert depth_at(["in", "front", "of", "it"], 0) == ("below", 3)
    assert depth_at(["behind", "it"], 0) == ("above", 1)
    assert depth_at(["nearest", "to", "where", "i'm", "standing"], 0) == ("bottom", 5)
    assert depth_at(["near", "to", "far"], 0) == ("bottom", 1)
    assert depth_at(["far", "left"], 0) is None  # an intensifier of the side
    assert depth_at(["the", "gear"], 0) is None
