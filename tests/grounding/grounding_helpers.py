"""Shared scene builders for the grounding tests."""

from __future__ import annotations

from covillm.catalog import load_catalog
from covillm.grounding import Grounding, ground
from covillm.synth.scenes import Scene, build_scene

CATALOG = load_catalog()


def scene(*parts: tuple[int, str, float, float]) -> Scene:
    """``(id, component, u, v)`` per part."""
    return build_scene([(c, u, v) for _, c, u, v in parts], CATALOG, ids=[i for i, *_ in parts])


def run(sc: Scene, *messages: str) -> Grounding:
    return ground(sc.detections, list(messages), CATALOG)


def steps(sc: Scene, *messages: str) -> list[tuple[str, int]] | None:
    g = run(sc, *messages)
    return list(g.steps) if g.ok else None
