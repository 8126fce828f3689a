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


TWO = scene((1, "big gear", 120, 120), (2, "medium gear", 320, 120), (3, "small gear", 520, 120),
            (4, "medium rectangular pin", 200, 360), (5, "small circular pin", 440, 360))


def test_swap_exchanges_two_steps_or_asks_which() -> None:
    first = "medium gear back middle, then small round pin front right"
    assert steps(TWO, first, "swap those") == [("small circular pin", 5), ("medium gear", 2)]
    three = "big gear back left, then the medium gear back middle, then the small gear back right"
    assert steps(TWO, three, "switch the big gear and the small gear") == [
        ("small gear", 3), ("medium gear", 2), ("big gear", 1)]
    g = run(TWO, three, "swap two of them")
    assert not g.ok and "swap" in (g.question or "")


def test_an_addition_after_one_placed_part_builds_on_it() -> None:
    # the first message names one part with no verb; "also" says it was a request
    assert steps(TWO, "small round pin front right", "also the big gear back left after it") == [
        ("small circular pin", 5), ("big gear", 1)]
    # an addition whose "before it" the order cannot keep is asked, never planned the other way
    assert not run(TWO, "small round pin front right", "also the big gear 1 before it").ok


def test_instead_with_a_new_place_moves_a_part_and_keeps_the_order() -> None:
    sc = scene((1, "medium gear", 150, 150), (2, "medium gear", 490, 150),
               (3, "big circular pin", 150, 350), (4, "small circular pin", 320, 420))
    first = "medium gear at the back left, then the small round pin at the front"
    assert steps(sc, first, "actually use the medium gear on the back right instead") == [
        ("medium gear", 2), ("small circular pin", 4)]
    # a place said from the part that moved may have meant its old place: asked
    g = run(sc, "medium gear at the back left, then the big round pin in front of it",
            "actually use the medium gear on the back right instead")
    assert not g.ok


def test_a_bare_number_after_a_plural_name_with_an_id_is_asked() -> None:
    sc = scene((1, "small gear", 80, 80), (2, "small gear", 80, 240), (3, "big gear", 300, 360))
    assert not run(sc, "small gears 1 and 2, then the big gear 3").ok
