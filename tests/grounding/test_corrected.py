"""A later message that says an earlier part was wrong (covillm.grounding.corrected)."""

from __future__ import annotations

from covillm.grounding.corrected import rejects_last
from tests.grounding.grounding_helpers import run, scene, steps

SC = scene((1, "big gear", 100, 240), (2, "medium rectangular pin", 330, 400),
           (3, "small rectangular pin", 330, 80), (4, "medium gear", 560, 240))


def test_rejecting_words() -> None:
    assert rejects_last(["oops", "not", "that", "one"])
    assert rejects_last(["wrong", "one", ",", "the", "pin", "at", "the", "top"])
    assert not rejects_last(["the", "pin", "is", "not", "on", "the", "left"])


def test_not_that_one_replaces_the_part_named_last() -> None:
    first = "big gear on the left, then the medium rectangular pin at the bottom"
    assert steps(SC, first) == [("big gear", 1), ("medium rectangular pin", 2)]
    assert steps(SC, first, "oops, not that one, the rectangular pin at the top, it's small") == [
        ("big gear", 1), ("small rectangular pin", 3)]


def test_a_correction_that_says_nothing_to_change_is_asked() -> None:
    first = "the big gear on the left first, then the medium gear on the right"
    assert steps(SC, first) == [("big gear", 1), ("medium gear", 4)]
    g = run(SC, first, "Hmm, I made a mistake with one of them.")
    assert not g.ok and "wrong" in (g.question or "")


def test_a_correction_with_its_own_order_is_read_not_asked() -> None:
    first = "the big gear on the left first, then the medium gear on the right"
    for fix in ("sorry, the other way round", "no, do them in reverse order"):
        assert steps(SC, first, fix) == [("medium gear", 4), ("big gear", 1)]
