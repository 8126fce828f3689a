"""Readings added after sets AW and AX: "after" as "afterwards", a relative "what is", "not A, it
is B", a step renumbering, "a different pin", "after B" with nothing before it, the middle of an
empty table."""

from __future__ import annotations

from tests.grounding.grounding_helpers import run, scene, steps

SC = scene((1, "medium gear", 100, 100), (2, "big circular pin", 540, 380),
           (3, "small rectangular pin", 320, 380), (4, "big gear", 540, 120))


def test_after_before_a_verb_or_a_comma_is_afterwards() -> None:
    assert steps(SC, "take big gear from right side top and after put medium gear which is in "
                     "left top corner") == [("big gear", 4), ("medium gear", 1)]
    assert steps(SC, "you take big gear at top right first. after, medium gear what is left of "
                     "it.") == [("big gear", 4), ("medium gear", 1)]


def test_not_a_it_is_b_replaces_a() -> None:
    first = "take medium gear top left and then big round pin bottom right"
    assert steps(SC, first, "sorry, not medium gear, it is big gear at right top") == [
        ("big gear", 4), ("big circular pin", 2)]


def test_steps_renumbered_in_a_later_message() -> None:
    order = "Step 1: big gear (#4)\nStep 2: medium gear (#1)\nStep 3: small rect pin (#3)"
    assert steps(SC, order, "Reorder: do step 3 first, then step 1, then step 2.") == [
        ("small rectangular pin", 3), ("big gear", 4), ("medium gear", 1)]
    assert steps(SC, order, "do step 2 first") == [
        ("medium gear", 1), ("big gear", 4), ("small rectangular pin", 3)]
    assert not run(SC, order, "do step 5 first, then step 1").ok


def test_a_different_part_of_a_kind_without_a_place_is_asked() -> None:
    g = run(SC, "1. big gear top right\n2. medium gear top left", "Scratch step 2, use a "
            "different gear instead.")
    assert not g.ok and "instead" in (g.question or "")


def test_after_b_with_a_named_part_before_it_and_no_step_is_asked() -> None:
    g = run(SC, "small rect pin at bottom middle, after big gear at top right")
    assert not g.ok and "'after'" in (g.question or "")


def test_the_middle_of_the_table_is_the_pictures_middle() -> None:
    # nothing lies in the middle third of the picture: no part is "in the middle of the table"
    assert not run(SC, "1. medium gear top left\n2. small rect pin in the middle of the "
                       "table").ok
    mid = scene((1, "medium gear", 100, 100), (2, "small rectangular pin", 330, 250),
                (3, "big gear", 540, 120))
    assert steps(mid, "1. medium gear top left\n2. small rect pin in the middle of the "
                      "table") == [("medium gear", 1), ("small rectangular pin", 2)]


def test_a_side_then_up_or_down_is_a_corner_and_halfway_is_the_middle() -> None:
    four = scene((1, "big circular pin", 150, 200), (2, "medium gear", 490, 200),
                 (3, "small circular pin", 150, 420), (4, "big rectangular pin", 490, 420))
    assert steps(four, "first medium gear right up, second big rect pin right down") == [
        ("medium gear", 2), ("big rectangular pin", 4)]
    side = scene((1, "big circular pin", 90, 240), (2, "small gear", 250, 150),
                 (3, "big gear", 560, 60), (4, "medium gear", 560, 420))
    assert steps(side, "just the big circular pin, left edge halfway down") == [
        ("big circular pin", 1)]
    # "from the bottom right up" stays a sort
    diag = scene((1, "medium rectangular pin", 100, 80), (2, "medium gear", 320, 240),
                 (3, "small circular pin", 540, 410))
    assert steps(diag, "Three parts on a diagonal from top left to bottom right: medium "
                       "rectangular pin, medium gear, small circular pin. Assemble them from the "
                       "bottom right up.") == [
        ("small circular pin", 3), ("medium gear", 2), ("medium rectangular pin", 1)]


def test_a_bare_listing_then_this_order_is_the_order() -> None:
    col = scene((1, "small gear", 320, 60), (4, "medium circular pin", 330, 240),
                (5, "big circular pin", 310, 420), (2, "big gear", 90, 240))
    assert steps(col, "small gear at top, medium round pin in center, big round pin at bottom. "
                      "this order, from top to bottom.") == [
        ("small gear", 1), ("medium circular pin", 4), ("big circular pin", 5)]
