"""Readings added after sets AS and AT: a size and a shape name a pin, "that is the second
piece", "for this assembly" gives no order, "the rest" with parts nobody named."""

from __future__ import annotations

from covillm.grounding.clause_kinds import bare_step
from covillm.grounding.ellipsis import complete_kinds
from tests.grounding.grounding_helpers import run, scene, steps

SC = scene((1, "small gear", 90, 240), (2, "big gear", 300, 240),
           (3, "small circular pin", 520, 90), (4, "big circular pin", 520, 390),
           (5, "medium rectangular pin", 300, 420))


def test_a_size_and_a_shape_name_a_pin() -> None:
    assert complete_kinds(["big", "circular", "right"]) == ["big", "circular", "pin", "right"]
    assert complete_kinds(["the", "small", "rectangular", "one"]) == (
        ["the", "small", "rectangular", "one"])
    # a kind said first is the topic of the sizes after it
    topic = ["the", "pin", ":", "big", "circular", "on", "the", "left"]
    assert complete_kinds(topic).count("pin") == 1
    assert steps(SC, "sm circ top R, lg circ bottom R, in that order") == [
        ("small circular pin", 3), ("big circular pin", 4)]


def test_that_is_the_nth_piece_is_the_step_of_the_part_just_named() -> None:
    assert bare_step(["that", "is", "the", "second", "piece"], None)
    assert not bare_step(["that", "is", "the", "small", "gear"], None)
    assert steps(SC, "The big gear in the middle goes in first. Left of it is the small gear; "
                     "that is the third piece. Second, the big circular pin at the bottom right."
                 ) == [("big gear", 2), ("big circular pin", 4), ("small gear", 1)]


def test_this_or_that_gives_an_order_only_before_order() -> None:
    g = run(SC, "For this job take the small gear on the left and the big gear in the middle. "
                "The order is important.")
    assert not g.ok and "order" in (g.question or "")
    assert steps(SC, "Take the small gear on the left and the big gear in the middle, in that "
                     "order.") == [("small gear", 1), ("big gear", 2)]


def test_the_rest_with_parts_nobody_named_is_asked() -> None:
    g = run(SC, "big gear in the middle, then the small gear on the left, then the rest")
    assert not g.ok and "rest" in (g.question or "")
    # said as a reason or denied, "the rest" asks for nothing
    assert steps(SC, "The big gear in the middle goes first, since everything else is built "
                     "around it. Then the small gear on the left.") == [
        ("big gear", 2), ("small gear", 1)]
    assert steps(SC, "The small gear is on the left. The rest you won't need. Assemble the small "
                     "gear.") == [("small gear", 1)]


def test_a_bare_listing_is_the_order_when_nothing_else_instructs() -> None:
    assert steps(SC, "#4 lg circ pin, #1 sm gear") == [("big circular pin", 4), ("small gear", 1)]
    assert steps(SC, "lg gear middle, sm gear far L, sm circ pin top R - small to big") == [
        ("small circular pin", 3), ("small gear", 1), ("big gear", 2)]
    # one part needs "only" or "just"; a name alone, or a colon's label, is no request
    assert steps(SC, "lg circ pin bottom R only") == [("big circular pin", 4)]
    assert steps(SC, "Just one part: the big gear, number 2.") == [("big gear", 2)]
    assert not run(SC, "sm gear far L").ok
    assert not run(SC, "Part 2: big gear. The leftmost part: small gear.").ok
    # with an instruction anywhere, a listing stays a description
    assert steps(SC, "sm gear far L, lg gear middle. Assemble the big gear.") == [("big gear", 2)]


ROW = scene((1, "small rectangular pin", 150, 400), (2, "medium rectangular pin", 320, 410),
            (3, "big rectangular pin", 490, 400), (4, "big gear", 320, 150),
            (5, "small circular pin", 560, 120))


def test_a_listing_runs_over_the_counted_group_said_before_it() -> None:
    assert steps(ROW, "There is a row of three rectangular pins along the front edge. From left "
                      "to right they are small, medium and big. Assemble them in that order.") == [
        ("small rectangular pin", 1), ("medium rectangular pin", 2), ("big rectangular pin", 3)]
    # a count that is not the listing's leaves the listing over every part: asked
    assert not run(ROW, "There are two rectangular pins along the front. From left to right they "
                        "are small, medium and big. Assemble them in that order.").ok


def test_a_side_said_after_a_relation_the_same_way_says_it_again() -> None:
    sc = scene((1, "medium circular pin", 90, 90), (2, "big circular pin", 550, 90),
               (3, "small gear", 90, 390), (4, "medium gear", 550, 390),
               (5, "small rectangular pin", 320, 240), (6, "big gear", 320, 400))
    assert steps(sc, "The small rectangular pin is in the middle, with the big gear just in "
                     "front of it, closer to you. Start with the pin, then the gear.") == [
        ("small rectangular pin", 5), ("big gear", 6)]
    # a side the other way still narrows: "below it, on the left" is no part here
    assert not run(sc, "The small rectangular pin is in the middle, with the big gear below it, "
                       "at the left. Start with the pin, then the gear.").ok


def test_one_placed_part_then_more_messages_is_the_request() -> None:
    # "the gear at the back right // it's a small one": the part, described over two messages
    sc = scene((1, "big gear", 120, 120), (2, "medium gear", 320, 120), (3, "small gear", 520, 120),
               (4, "small circular pin", 440, 360))
    assert steps(sc, "the gear at the back right", "it's a small one") == [("small gear", 3)]
    assert not run(sc, "the gear at the back right").ok  # one message, no verb: a description
