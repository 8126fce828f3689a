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


GRID6 = scene((1, "big gear", 130, 130), (2, "small rectangular pin", 330, 110),
              (3, "medium circular pin", 520, 140), (4, "small gear", 150, 330),
              (5, "big rectangular pin", 340, 350), (6, "medium gear", 510, 340))


def test_a_short_name_its_place_and_the_full_name_are_one_part() -> None:
    assert steps(GRID6, "the gear in the bottom left small gear then the gear in the bottom "
                        "right medium gear") == [("small gear", 4), ("medium gear", 6)]


def test_a_sorted_group_whose_items_follow_in_that_order() -> None:
    text = ("All three gears, biggest first, big gear top left, then medium gear bottom right, "
            "then the small gear bottom left.")
    assert steps(GRID6, text) == [("big gear", 1), ("medium gear", 6), ("small gear", 4)]
    # without punctuation: the group ends at its "first"
    assert steps(GRID6, "gears all three biggest first big gear top left then medium gear "
                        "bottom right then the small gear bottom left") == [
        ("big gear", 1), ("medium gear", 6), ("small gear", 4)]
    # items against the group's sort: asked
    assert steps(GRID6, text.replace("biggest first", "smallest first")) is None


SPREAD = scene((1, "big gear", 500, 380), (2, "small circular pin", 420, 420),
               (3, "medium rectangular pin", 560, 300), (4, "small gear", 150, 120),
               (5, "big rectangular pin", 260, 160))


def test_a_place_then_the_full_name_without_is() -> None:
    assert steps(SPREAD, "the second from the left, the big rectangular pin. do it.") == [
        ("big rectangular pin", 5)]
    # a short name and its place, then the full name
    assert steps(SPREAD, "the gear at the top left, small gear, then the pin right of it, the "
                         "big rectangular pin") == [("small gear", 4), ("big rectangular pin", 5)]


def test_a_side_said_before_the_count() -> None:
    assert steps(SPREAD, "from the right, the second one is the big gear. do it") == [
        ("big gear", 1)]
    assert steps(SPREAD, "from the left, the second one, that's the big rectangular pin. do "
                         "it") == [("big rectangular pin", 5)]


PINS = scene((1, "small rectangular pin", 150, 420), (2, "medium rectangular pin", 480, 410),
             (3, "big rectangular pin", 300, 120), (4, "medium gear", 140, 180))


def test_names_said_first_and_placed_later_are_an_introduction() -> None:
    text = ("small, medium and big rectangular pins. the big one is at the back, the "
            "small one is front left and the medium, front right. do small, medium, big.")
    assert steps(PINS, text) == [("small rectangular pin", 1), ("medium rectangular pin", 2),
                                 ("big rectangular pin", 3)]
    # a name never placed is still asked about
    assert steps(PINS, "the medium gear. the big rectangular pin is at the back. do both.") is None


def test_sides_said_within_a_kind_no_place_can_bound_are_asked() -> None:
    # "the right one" of the two round pins is not the rightmost part (#4, a gear)
    sc = scene((1, "medium circular pin", 200, 200), (2, "big circular pin", 420, 210),
               (3, "medium gear", 310, 380), (4, "small gear", 560, 80))
    assert steps(sc, "the two round pins, the right one is the big circular pin and the left "
                     "one is the medium circular pin. do the medium then the big.") is None


TRIO = scene((1, "medium gear", 320, 240), (2, "medium circular pin", 560, 100),
             (3, "big circular pin", 80, 90), (4, "small rectangular pin", 100, 420))


def test_an_order_said_over_two_messages_goes_on() -> None:
    # the first message is a bare item, the second goes on from it
    assert steps(TRIO, "small rectangular pin bottom left",
                 "and after that the medium gear in the middle too") == [
        ("small rectangular pin", 4), ("medium gear", 1)]
    # "then ..." opening the instruction of a later message adds to the earlier one
    assert steps(TRIO, "medium gear first", "the one in the middle then the medium circular pin "
                                            "top right") == [
        ("medium gear", 1), ("medium circular pin", 2)]


def test_just_that_one_is_its_own_instruction_in_speech() -> None:
    assert steps(TRIO, "the round one on the top right the medium circular pin just that one "
                       "nothing else") == [("medium circular pin", 2)]


SIX = scene((1, "small circular pin", 80, 60), (2, "big rectangular pin", 600, 70),
            (3, "medium gear", 250, 200), (4, "small gear", 420, 240),
            (5, "big circular pin", 90, 420), (6, "medium rectangular pin", 580, 430))


def test_the_two_in_the_middle_scope_the_places_said_after() -> None:
    text = ("the two gears in the middle the left one is the medium gear the right one is the "
            "small gear small one first then the medium")
    assert steps(SIX, text) == [("small gear", 4), ("medium gear", 3)]
    assert steps(SIX, "Of the two in the middle, the left one is the medium gear and the right "
                      "one is the small gear. Small one first, then the medium.") == [
        ("small gear", 4), ("medium gear", 3)]


ROW5 = scene((1, "medium rectangular pin", 90, 200), (2, "big circular pin", 240, 380),
             (3, "small gear", 380, 110), (4, "medium gear", 560, 300),
             (5, "small circular pin", 450, 420))


def test_a_list_of_places_that_goes_on_with_then_describes() -> None:
    assert steps(ROW5, "counting from the left the second one is the big circular pin then "
                       "from the right the second one is the small circular pin put the small "
                       "one in first") == [("small circular pin", 5), ("big circular pin", 2)]
    # a name again right after a name starts a clause
    assert steps(ROW5, "the gear at the back is the small gear and the gear on the right is "
                       "the medium gear medium gear goes first then the small gear") == [
        ("medium gear", 4), ("small gear", 3)]


def test_a_name_and_its_id_before_then_is_the_first_step() -> None:
    assert steps(SPREAD, "the small circular pin, number two, then the big gear, number one.") == [
        ("small circular pin", 2), ("big gear", 1)]


def test_the_whole_order_said_again_is_no_conflict() -> None:
    text = ("top left there's the small gear and to the right of it the big rectangular pin. "
            "rectangular pin then the gear, wait, is that right, yeah, pin then gear.")
    assert steps(SPREAD, text) == [("big rectangular pin", 5), ("small gear", 4)]
    # a part said twice in a different order still asks
    assert steps(SPREAD, "top left there's the small gear and to the right of it the big "
                         "rectangular pin. pin then gear then pin.") is None


def test_an_id_in_brackets_after_an_anchor_is_the_anchors() -> None:
    sc = scene((1, "big gear", 100, 410), (2, "medium rectangular pin", 240, 300),
               (3, "small circular pin", 380, 190), (4, "big circular pin", 520, 80))
    text = ("#2 is the medium rectangular pin, the one next to the big gear (#1). The big gear "
            "must come after the pin.")
    assert steps(sc, text) == [("medium rectangular pin", 2), ("big gear", 1)]
    # the place said again must agree with the id
    assert steps(sc, text.replace("#2 is", "#3 is")) is None
