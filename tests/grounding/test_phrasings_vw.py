"""Phrasings left over from sets V (a supervisor at length) and W (English as a second language),
each a general rule with a layout of its own here."""

from __future__ import annotations

from covillm.grounding.ellipsis import postnominal
from tests.grounding.grounding_helpers import scene, steps

ROW = scene((1, "big gear", 120, 240), (2, "small circular pin", 320, 230),
            (3, "medium rectangular pin", 500, 245))
DIAG = scene((1, "small circular pin", 100, 80), (2, "medium gear", 250, 200),
             (3, "big circular pin", 400, 320), (4, "small rectangular pin", 550, 420))


def test_a_size_or_shape_said_after_the_noun() -> None:
    def moved(text: str) -> str:
        return " ".join(postnominal(text.split(" ")))

    assert moved("the gear medium is second") == "the medium gear is second"
    assert moved("the pin rectangular medium") == "the medium rectangular pin"
    # two names in a row are not one
    assert moved("small gear medium pin") == "small gear medium pin"
    assert steps(DIAG, "The gear medium is second from the left side. Put it first, then the "
                       "pin circular big, right of it.") == [
        ("medium gear", 2), ("big circular pin", 3)]


def test_it_first_is_its_own_step_not_the_next_items() -> None:
    assert steps(ROW, "The medium rectangular pin is at the right. Assemble it first, then the "
                      "big gear which lies at the left.") == [
        ("medium rectangular pin", 3), ("big gear", 1)]


def test_it_after_a_relation_word_is_an_anchor_not_an_object() -> None:
    assert steps(DIAG, "The medium gear is second from the left. Put it first, after it the big "
                       "circular pin which is next to it on the right.") == [
        ("medium gear", 2), ("big circular pin", 3)]


def test_a_look_at_a_row_is_no_step() -> None:
    row = scene((1, "medium circular pin", 80, 100), (2, "big gear", 200, 110),
                (3, "small rectangular pin", 320, 95), (4, "medium gear", 440, 105))
    assert steps(row, "Take a look at the row along the top of the picture. The second one from "
                      "the left is the big gear and the rightmost one is the medium gear. "
                      "Assemble them in the order I described them.") == [
        ("big gear", 2), ("medium gear", 4)]


def test_a_work_orders_destination_and_what_stays_on_the_table() -> None:
    sc = scene((1, "big gear", 120, 240), (2, "small circular pin", 260, 235),
               (3, "medium rectangular pin", 400, 245), (4, "medium gear", 530, 240))
    # "install on the big gear": the step's own part goes there; the gear is no second item
    assert steps(sc, "Step 1: #1 is the big gear. Place it first.\nStep 2: #2 is the small "
                     "circular pin. Install on the big gear.") == [
        ("big gear", 1), ("small circular pin", 2)]
    assert steps(sc, "#4 is the medium gear, #3 the medium rectangular pin. Gear first, then the "
                     "pin. Note: the other pins stay on the table.") == [
        ("medium gear", 4), ("medium rectangular pin", 3)]
    assert steps(sc, "#4 is the medium gear, #2 the small circular pin. Pin first, then the "
                     "gear. Leave the other two.") == [
        ("small circular pin", 2), ("medium gear", 4)]


def test_a_presenters_asides() -> None:
    sc = scene((1, "medium gear", 100, 300), (2, "big circular pin", 230, 290),
               (3, "big gear", 380, 310), (4, "small rectangular pin", 520, 300))
    # "all the way on the left" is the leftmost, not "all" parts; "our big gear" is a name
    assert steps(sc, "Robot, the part all the way on the left is the medium gear, and the bigger "
                     "gear, the third one from the left, is our big gear. The big one goes in "
                     "before the medium one.") == [("big gear", 3), ("medium gear", 1)]


def test_go_ahead_with_one_part_named() -> None:
    one = scene((1, "big rectangular pin", 300, 250))
    assert steps(one, "okay uh the part you see is the large rectangular pin",
                 "yeah go ahead assemble it") == [("big rectangular pin", 1)]
    assert steps(one, "only 1 part: big rect pin. go") == [("big rectangular pin", 1)]
    # with nothing named there is nothing to go ahead with
    assert steps(one, "go ahead") is None


def test_starting_at_one_end_lists_the_parts_from_there() -> None:
    sc = scene((1, "medium rectangular pin", 110, 400), (2, "small gear", 250, 300),
               (3, "big circular pin", 390, 200), (4, "big gear", 530, 100))
    text = ("The parts form a diagonal running from the near left to the far right. Starting at "
            "the near end: medium rectangular pin, small gear, big circular pin, big gear. "
            "Assemble the two gears, big one first.")
    assert steps(sc, text) == [("big gear", 4), ("small gear", 2)]
    # where a turn starts is no listing
    tri = scene((1, "big gear", 320, 90), (2, "medium circular pin", 150, 380),
                (3, "small rectangular pin", 500, 390))
    assert steps(tri, "The big gear is at the top. The medium circular pin is at the bottom left, "
                      "the small rectangular pin at the bottom right. Assemble all three, "
                      "counterclockwise starting from the top.") == [
        ("big gear", 1), ("medium circular pin", 2), ("small rectangular pin", 3)]


def test_it_in_a_later_message_is_the_part_named_before() -> None:
    sc = scene((1, "medium gear", 100, 250), (2, "small rectangular pin", 240, 240),
               (3, "big circular pin", 390, 255), (4, "small gear", 540, 245))
    assert steps(sc, "number three is the big round pin",
                 "and the square pin next to it on the left, that's the small one",
                 "do the square pin first, then the round one") == [
        ("small rectangular pin", 2), ("big circular pin", 3)]


def test_furthest_down_is_the_lowest_and_a_turn_may_start_without_from() -> None:
    sc = scene((1, "big gear", 320, 240), (2, "small circular pin", 120, 100),
               (3, "small rectangular pin", 520, 110), (4, "medium circular pin", 330, 430))
    assert steps(sc, "The part furthest down is the medium circular pin. The big gear is right "
                     "above it. Assemble the pin after the gear.") == [
        ("big gear", 1), ("medium circular pin", 4)]
    sq = scene((1, "big gear", 150, 130), (2, "small circular pin", 480, 90),
               (3, "medium circular pin", 130, 400), (4, "big rectangular pin", 500, 410))
    assert steps(sq, "The big gear is top left, the small circular pin top right, the medium "
                     "circular pin bottom left and the big rectangular pin bottom right. Assemble "
                     "all four clockwise starting top left.") == [
        ("big gear", 1), ("small circular pin", 2), ("big rectangular pin", 4),
        ("medium circular pin", 3)]
