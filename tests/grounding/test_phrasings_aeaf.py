"""Phrasings of sets AE (places relative to the operator, compass and clock words) and AF
(terse radio orders), each a general rule with a layout of its own here."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

FIVE = scene((1, "big circular pin", 100, 300), (2, "medium circular pin", 250, 120),
             (3, "small circular pin", 400, 340), (4, "big gear", 540, 200),
             (5, "medium gear", 200, 430))


def test_compass_words_are_the_pictures_sides() -> None:
    assert steps(FIVE, "The part on the east edge is the big gear. Assemble it.") == [
        ("big gear", 4)]
    assert steps(FIVE, "The big circular pin is the westernmost part, the medium circular pin "
                       "the one in the north. Pin in the north first, then the west one.") == [
        ("medium circular pin", 2), ("big circular pin", 1)]


def test_two_extremes_that_pick_two_parts_ask() -> None:
    # farthest from me is #2, the west edge is #1: the words contradict each other
    assert steps(FIVE, "The big circular pin is the one farthest from me, over on the west "
                       "edge. Put it in, then the medium gear nearest me.") is None
    # a side and a half are one region
    assert steps(FIVE, "The small circular pin is on the right side, lower half. Assemble "
                       "it.") == [("small circular pin", 3)]


def test_a_place_word_not_known_is_asked_not_dropped() -> None:
    assert steps(FIVE, "The big gear is the rightmost part, on the starboard edge. Assemble "
                       "it.") is None


ROW5 = scene((1, "big gear", 120, 300), (2, "small circular pin", 260, 310),
             (3, "medium gear", 400, 290), (4, "big circular pin", 540, 300),
             (5, "small rectangular pin", 330, 120))


def test_radio_procedure_words_carry_nothing() -> None:
    from covillm.grounding.disfluency import without_prowords

    assert without_prowords(["far", "right", ".", "over", "."]) == ["far", "right", "."]
    assert without_prowords(["the", "one", "over", "there"]) == ["the", "one", "over", "there"]
    assert steps(ROW5, "three parts. front row. big gear first, far left. medium gear next, "
                       "third from left. big circular pin last, far right. over.") == [
        ("big gear", 1), ("medium gear", 3), ("big circular pin", 4)]


def test_an_order_said_over_three_messages_that_each_go_on() -> None:
    t = scene((1, "medium gear", 100, 240), (2, "small rectangular pin", 320, 230),
              (3, "big gear", 540, 240), (4, "big circular pin", 320, 420),
              (5, "small gear", 320, 60))
    assert steps(t, "copy. start with the big circular pin, bottom center. over.",
                 "then the top center one, small gear. over.",
                 "then the pin in the middle, small rectangular pin. out.") == [
        ("big circular pin", 4), ("small gear", 5), ("small rectangular pin", 2)]


def test_counting_from_the_one_nearest_me() -> None:
    col = scene((1, "medium rectangular pin", 300, 60), (2, "small gear", 330, 150),
                (3, "big rectangular pin", 310, 250), (4, "medium gear", 340, 350),
                (5, "small rectangular pin", 320, 440))
    assert steps(col, "They're lined up in a column running away from me. Counting from the one "
                      "nearest me: the first is the small rectangular pin, the second is the "
                      "medium gear. Medium gear first, then the small rectangular pin.") == [
        ("medium gear", 4), ("small rectangular pin", 5)]


def test_a_group_said_as_a_sentence_scopes_the_next_ones() -> None:
    sc = scene((1, "small gear", 130, 200), (2, "big gear", 300, 180), (3, "medium gear", 470, 220),
               (4, "small rectangular pin", 220, 400), (5, "big rectangular pin", 420, 410))
    assert steps(sc, "two rect pins up front. fat one on the right, big rectangular pin. skinny "
                     "one on the left, small rectangular pin. fat one first. over.") == [
        ("big rectangular pin", 5), ("small rectangular pin", 4)]


def test_them_with_one_part_asks_and_a_size_sort_down_to_the_smallest() -> None:
    from covillm.grounding import Grounder
    from covillm.grounding.unsettled import miscounted
    from tests.grounding.grounding_helpers import CATALOG

    g = Grounder(CATALOG)
    clauses = g.clauses("do them biggest first")
    assert miscounted(clauses, ["small gear"], g._fits)
    assert not miscounted(clauses, ["small gear", "big gear"], g._fits)
    sc = scene((1, "small gear", 100, 80), (2, "medium gear", 540, 90),
               (3, "small circular pin", 300, 220), (4, "big circular pin", 360, 260),
               (5, "medium circular pin", 300, 300), (6, "big gear", 320, 420))
    assert steps(sc, "the three round pins in the middle bunch. the top one of them is the small "
                     "circular pin, the one to the right is the big circular pin, and the lower "
                     "one, that's the medium. do them biggest first, down to the smallest.") == [
        ("big circular pin", 4), ("medium circular pin", 5), ("small circular pin", 3)]


def test_a_listing_runs_along_the_line_a_heading_sentence_named() -> None:
    sc = scene((1, "medium circular pin", 100, 80), (2, "medium rectangular pin", 110, 240),
               (3, "small gear", 90, 400), (4, "big gear", 450, 160),
               (5, "big rectangular pin", 470, 360))
    assert steps(sc, "left column. three parts. count from the back: medium circular pin, "
                     "medium rectangular pin, small gear. do them front to back. over.") == [
        ("small gear", 3), ("medium rectangular pin", 2), ("medium circular pin", 1)]
