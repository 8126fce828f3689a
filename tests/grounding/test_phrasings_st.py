"""Phrasings met at first contact with sets S and T (written by a session that never saw the
grounder), each fixed as a general rule; the first four were wrong plans at first contact."""

from __future__ import annotations

from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import vocabulary_for
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

COLUMN3 = scene((1, "medium gear", 320, 100), (2, "big circular pin", 330, 240),
                (3, "small gear", 315, 380))
GRID = scene((1, "big gear", 130, 120), (2, "small rectangular pin", 320, 125),
             (3, "medium circular pin", 510, 115), (4, "medium gear", 140, 350),
             (5, "small circular pin", 320, 355), (6, "big rectangular pin", 500, 345))
LEFT_COLUMN = scene((1, "small gear", 150, 100), (2, "medium circular pin", 155, 240),
                    (3, "big rectangular pin", 145, 380), (4, "big gear", 480, 240))
SCATTER = scene((1, "small circular pin", 280, 80), (2, "medium circular pin", 400, 90),
                (3, "big gear", 120, 330), (4, "small gear", 330, 300),
                (5, "big rectangular pin", 540, 400))


def _tokens(text: str) -> list[str]:
    return tokenize(text, vocabulary_for(CATALOG))


def test_a_correction_in_a_later_message_takes_the_place_back() -> None:
    assert _tokens("wait no")[0] == "wait"  # not "repaired" into the verb "want"
    first = ("the medium gear is at the top and the small gear uh that's the one in the middle, "
             "assemble the small gear then the medium gear")
    assert steps(COLUMN3, first) == [("small gear", 2), ("medium gear", 1)]
    # the middle one is now the pin: the small gear has no place left, so ask (never crash)
    assert steps(COLUMN3, first, "wait no the middle one is the round pin the big one") is None


def test_right_behind_is_an_intensified_relation() -> None:
    assert "right" not in _tokens("the one right behind it")
    said = ("the one in the middle of the front row is the small round pin and the one right "
            "behind it is the small square pin yeah do the square one first")
    assert steps(GRID, said) == [("small rectangular pin", 2), ("small circular pin", 5)]


def test_the_column_said_again_is_the_column_named_before() -> None:
    assert _tokens("from near to far")[:4] == ["from", "bottom", "to", "top"]
    listing = "Left column, from far to near: small gear, medium round pin, big rectangular pin."
    assert steps(LEFT_COLUMN, listing, "Assemble the column from near to far.") == [
        ("big rectangular pin", 3), ("medium circular pin", 2), ("small gear", 1)]


def test_a_group_heading_with_its_kind_scopes_its_items() -> None:
    said = ("The pair at the top are both round pins: the small one is on the left, the medium "
            "one on the right. Assemble the medium round pin, then the small one.")
    assert steps(SCATTER, said) == [("medium circular pin", 2), ("small circular pin", 1)]


LONE = scene((1, "big rectangular pin", 300, 250))
PAIR = scene((1, "medium gear", 220, 260), (2, "small rectangular pin", 420, 260))
TRIANGLE = scene((1, "medium gear", 320, 110), (2, "big circular pin", 180, 360),
                 (3, "small rectangular pin", 460, 360))


def test_one_part_in_view_and_one_name_said_is_that_part() -> None:
    said = "there's just one thing there it's the big rectangular pin go ahead and put it in"
    assert steps(LONE, said) == [("big rectangular pin", 1)]
    assert steps(LONE, "A single part is on the table: the big rectangular pin. Assemble it.") == [
        ("big rectangular pin", 1)]
    # two names for one part in view: which is it?
    assert steps(LONE, "Assemble the big rectangular pin and the small gear.") is None
    assert steps(PAIR, "Assemble the medium gear.") is None  # two parts: where is it?


def test_a_message_that_goes_on_adds_to_the_instruction_before() -> None:
    first = "the one on the left is the medium gear put that in"
    assert steps(PAIR, first, "and then the pin too it's the small square pin on the right") == [
        ("medium gear", 1), ("small rectangular pin", 2)]
    # a new instruction that leaves out a part asked for before, without saying it changes the
    # request, may add to it or replace it: asked (unsettled.dropped); said as a change, it replaces
    assert steps(PAIR, first, "The small rectangular pin is on the right. Assemble it.") is None
    assert steps(PAIR, first, "Actually, the small rectangular pin is on the right. Assemble "
                              "only it.") == [("small rectangular pin", 2)]


def test_two_places_then_the_name_describe_one_part() -> None:
    said = ("The part at the back, on its own, is the medium gear. Of the two parts in front, the "
            "left one is the big circular pin and the right one is the small rectangular pin. "
            "Assemble in reverse of the order I listed them.")
    assert steps(TRIANGLE, said) == [("small rectangular pin", 3), ("big circular pin", 2),
                                     ("medium gear", 1)]


ROW3 = scene((1, "big gear", 150, 240), (2, "small circular pin", 320, 235),
             (3, "medium rectangular pin", 490, 245))
SQUARE = scene((1, "big gear", 200, 150), (2, "medium gear", 440, 150),
               (3, "small circular pin", 200, 340), (4, "medium rectangular pin", 440, 340))


def test_speech_without_punctuation_starts_a_clause_after_a_name() -> None:
    said = ("left one big gear middle one small round pin right one medium square pin do them "
            "right to left")
    assert steps(ROW3, said) == [("medium rectangular pin", 3), ("small circular pin", 2),
                                 ("big gear", 1)]
    said = ("top left is the big gear top right is the medium gear do the medium one first then "
            "the big one")
    assert steps(SQUARE, said) == [("medium gear", 2), ("big gear", 1)]
    # a place that ends an item belongs to the name before it
    said = "big gear top left, medium gear top right. assemble the medium gear."
    assert steps(SQUARE, said) == [("medium gear", 2)]


CLUSTERS = scene((1, "big gear", 110, 150), (2, "small circular pin", 200, 250),
                 (3, "medium rectangular pin", 100, 340), (4, "medium gear", 470, 200),
                 (5, "small rectangular pin", 540, 300))


def test_a_counted_group_by_a_side_scopes_the_places_after_it() -> None:
    said = ("Of the three parts on the left, the top one is the big gear, the one furthest right "
            "is the small circular pin and the bottom one is the medium rectangular pin. "
            "Assemble the pin on the right of that group first, then the gear.")
    got = run(CLUSTERS, said)
    assert got.cues.assignments == {"big gear": 1, "small circular pin": 2,
                                    "medium rectangular pin": 3}
    said = ("The pair on the right side: the upper one is the medium gear, the lower one is the "
            "small rectangular pin. Install the pin first, then the gear.")
    assert steps(CLUSTERS, said) == [("small rectangular pin", 5), ("medium gear", 4)]


def test_a_row_listed_then_same_order_keeps_the_order_named() -> None:
    first = "back row left to right is big gear little square pin medium round pin"
    assert steps(GRID, first, "do just the back row, same order") == [
        ("big gear", 1), ("small rectangular pin", 2), ("medium circular pin", 3)]
    assert steps(GRID, first, "do just the back row") is None  # which order?


def test_a_row_said_first_carries_to_the_items_after_it() -> None:
    said = ("front row uh left one medium gear, middle one small round pin, right one big square "
            "pin")
    assert steps(GRID, said, "assemble the front row right to left") == [
        ("big rectangular pin", 6), ("small circular pin", 5), ("medium gear", 4)]


ROWS2 = scene((1, "big gear", 150, 140), (2, "medium gear", 320, 140), (3, "small gear", 490, 140),
              (4, "big circular pin", 150, 340), (5, "medium circular pin", 320, 340),
              (6, "small circular pin", 490, 340))


def test_sizes_listed_before_a_kind_in_the_plural_take_that_kind() -> None:
    from covillm.grounding.ellipsis import sizes_of_a_kind

    assert sizes_of_a_kind(_tokens("big, medium and small circular pins")) == [
        "big", "circular", "pin", ",", "medium", "circular", "pin", "and", "small", "circular",
        "pin"]
    said = ("Back row, left to right: big gear, medium gear, small gear. Front row, left to "
            "right: big, medium and small circular pins. Assemble the front row from the left.")
    assert steps(ROWS2, said) == [("big circular pin", 4), ("medium circular pin", 5),
                                  ("small circular pin", 6)]


def test_the_column_on_a_side_is_that_sides_column() -> None:
    assert _tokens("in the column on the left")[-2:] == ["left", "column"]
    said = ("The part standing alone on the right is the big gear. In the column on the left, "
            "the middle part is the medium circular pin. Mount the pin, then the gear.")
    assert steps(LEFT_COLUMN, said) == [("medium circular pin", 2), ("big gear", 4)]


ROW5 = scene((1, "big gear", 80, 240), (2, "medium circular pin", 200, 230),
             (3, "small gear", 320, 245), (4, "small rectangular pin", 440, 235),
             (5, "medium gear", 560, 240))


def test_counting_from_a_side_then_names_is_a_listing_and_by_size_is_an_order() -> None:
    assert "near" not in _tokens("assemble the gears by size")
    said = ("The five parts are in one row. Counting from the left: big gear, medium circular "
            "pin, small gear, small rectangular pin, medium gear. Assemble the gears by size, "
            "largest first, then the pins in the order listed.")
    assert steps(ROW5, said) == [("big gear", 1), ("medium gear", 5), ("small gear", 3),
                                 ("medium circular pin", 2), ("small rectangular pin", 4)]


def test_a_heading_said_over_two_clauses_before_a_colon() -> None:
    said = ("Front area, three parts: the big gear at the far left, the small gear roughly in the "
            "centre, the big rectangular pin near the front right corner. Sequence: small gear, "
            "big rectangular pin, big gear.")
    assert steps(SCATTER, said) == [("small gear", 4), ("big rectangular pin", 5),
                                    ("big gear", 3)]


def test_the_one_in_between_is_between_the_two_parts_named_before() -> None:
    said = ("okay the far one is the medium gear the near one is the small gear and the one in "
            "between is the big round pin. assemble the pin")
    assert steps(COLUMN3, said) == [("big circular pin", 2)]


def test_a_part_said_first_after_its_group_leads_the_group() -> None:
    # it had planned the small gear first: the group's other gear went ahead of the item
    said = ("the top one is the medium gear, the bottom one is the small gear, the middle one is "
            "the big round pin. gears first, bigger gear first, then the pin")
    assert steps(COLUMN3, said) == [("medium gear", 1), ("small gear", 3),
                                    ("big circular pin", 2)]
    said = ("the top one is the medium gear, the bottom one is the small gear. assemble the two "
            "gears, the small one first")
    assert steps(COLUMN3, said) == [("small gear", 3), ("medium gear", 1)]


FOUR_AND_ONE = scene((1, "small gear", 270, 190), (2, "big circular pin", 370, 190),
                     (3, "medium rectangular pin", 270, 290), (4, "small circular pin", 370, 290),
                     (5, "big gear", 90, 410))


def test_in_the_cluster_is_every_part_but_the_one_by_itself() -> None:
    said = ("In the cluster, the small circular pin is the front right part, and the part "
            "diagonally opposite it is the small gear. Assemble the small gear, then the small "
            "circular pin.")
    assert steps(FOUR_AND_ONE, said) == [("small gear", 1), ("small circular pin", 4)]
    said = ("Four parts are grouped in the middle, and one part is by itself in the front left "
            "corner; that one is the big gear. In the group, the back-left part is the small "
            "gear. Assemble the small gear, then the big gear.")
    assert steps(FOUR_AND_ONE, said) == [("small gear", 1), ("big gear", 5)]
