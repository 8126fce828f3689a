"""Phrasings of sets AC (a trainee thinking aloud) and AD (a speech-recognition transcript),
each a general rule with its own layout here (not the sets' sentences)."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

CORNERS = scene((1, "big gear", 520, 90), (2, "small rectangular pin", 110, 400),
                (3, "medium circular pin", 300, 250), (4, "small gear", 110, 90))


def test_a_bare_item_before_then_is_the_first_step() -> None:
    assert steps(CORNERS, "big gear in the corner top right then the small rectangular pin "
                          "bottom left") == [("big gear", 1), ("small rectangular pin", 2)]
    # a statement before "then" does not say what comes first
    assert steps(CORNERS, "The big gear is top right; then the small rectangular pin bottom "
                          "left.") is None
