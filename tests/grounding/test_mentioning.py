"""What a mention names (covillm.grounding.mentioning)."""

from __future__ import annotations

from covillm.grounding import Grounder
from covillm.grounding.language import Mention
from covillm.grounding.locator import Locator
from covillm.grounding.spatial import Point
from tests.grounding.grounding_helpers import CATALOG

G = Grounder(CATALOG)


def test_canonical_names_and_fits() -> None:
    assert G._canonical(Mention(size="big", noun="gear")) == "big gear"
    assert G._canonical(Mention(size="big", noun="pin")) is None  # a pin needs its shape
    assert G._fits(Mention(noun="gear"), "small gear")
    assert not G._fits(Mention(noun="gear"), "small circular pin")


def test_two_extremes_that_pick_two_parts() -> None:
    pts = [Point(1, 100, 300, 1), Point(2, 250, 120, 1), Point(3, 540, 200, 1)]
    top, left = Locator(v="top"), Locator(h="left")
    assert G._two_extremes(top, left, pts) is not None  # #2 is topmost, #1 leftmost
    assert G._two_extremes(Locator(v="top"), Locator(h="middle", v="middle"), pts) is None
