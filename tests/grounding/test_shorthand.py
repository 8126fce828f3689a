"""Shorthand typed at the cell (covillm.grounding.shorthand and the vocabulary's abbreviations)."""

from __future__ import annotations

from covillm.grounding.shorthand import expand, orders
from covillm.grounding.tokens import tokenize
from covillm.grounding.vocabulary import vocabulary_for
from tests.grounding.grounding_helpers import CATALOG, scene, steps


def _tokens(text: str) -> list[str]:
    return tokenize(text, vocabulary_for(CATALOG))


def test_abbreviations_are_the_words_they_stand_for() -> None:
    assert _tokens("sm circ pin, med gear, lg rect pin") == [
        "small", "circular", "pin", ",", "medium", "gear", ",", "big", "rectangular", "pin"]
    assert _tokens("gear on L, btm R")[2:] == ["left", ",", "bottom", "right"]
    assert expand("tl") == ("top", "left")
    assert _tokens("TL big gear") == ["top", "left", "big", "gear"]


def test_arrows_order_unless_they_link_a_place_or_id_to_a_name() -> None:
    assert "then" in _tokens("big gear -> med gear")
    assert _tokens("btm -> mid -> top").count("then") == 2
    assert _tokens("#1 -> #3") == ["id1", "then", "id3"]
    assert _tokens("top left -> small gear") == ["top", "left", "->", "small", "gear"]
    assert _tokens("left -> right") == ["left", "to", "right"]  # a direction


def test_bare_numbers_in_an_order_are_ids() -> None:
    assert orders(["order", "2", ",", "1", ",", "5"]) == ["order", "id2", ",", "id1", ",", "id5"]
    assert orders(["3", "then", "1"]) == ["id3", "then", "id1"]
    assert orders(["the", "3", "part", "then"]) == ["the", "3", "part", "then"]  # one number


ROW4 = scene((1, "big gear", 110, 240), (2, "small circular pin", 250, 235),
             (3, "medium rectangular pin", 390, 245), (4, "medium gear", 530, 240))
TRIANGLE = scene((1, "medium gear", 320, 90), (2, "big circular pin", 160, 370),
                 (3, "small circular pin", 480, 370))


def test_notes_from_a_tablet() -> None:
    assert steps(ROW4, "lft to rt: lg gear, sm circ pin, med rect pin, med gear. asemble in that "
                 "order") == [("big gear", 1), ("small circular pin", 2),
                              ("medium rectangular pin", 3), ("medium gear", 4)]
    assert steps(ROW4, "#3 med rect pin; #1 lg gear; 3 then 1") == [
        ("medium rectangular pin", 3), ("big gear", 1)]
    assert steps(TRIANGLE, "top = med gear, btm L = lg circ pin, btm R = sm circ pin. big pin -> "
                 "gear -> small pin") == [("big circular pin", 2), ("medium gear", 1),
                                          ("small circular pin", 3)]


def test_a_step_claimed_twice_asks() -> None:
    assert steps(TRIANGLE, "#1 = med gear, #3 = sm circ pin. pin last, gear 2nd") is None


def test_add_in_a_later_message_goes_on_from_the_order_before() -> None:
    first = "btm R = sm circ pin; top = med gear. sm pin then gear"
    assert steps(TRIANGLE, first, "add lg circ pin (btm L) at the end") == [
        ("small circular pin", 3), ("medium gear", 1), ("big circular pin", 2)]


def test_spelled_numbers_between_order_marks_are_ids() -> None:
    sc = scene((1, "medium circular pin", 540, 70), (2, "big gear", 400, 180),
               (3, "small gear", 260, 290), (4, "big rectangular pin", 120, 400))
    assert steps(sc, "Number three is the small gear, number one is the medium round pin, and "
                     "number two is the big gear. Go in the order two, three, one.") == [
        ("big gear", 2), ("small gear", 3), ("medium circular pin", 1)]
    # a count in an order is not an id
    assert "id2" not in _tokens("order: two gears, then the pin")
    assert "id1" not in _tokens("then the big one, then the small one")


def test_ids_alone_or_after_a_verb_are_an_order() -> None:
    sc = scene((1, "medium gear", 320, 90), (2, "small rectangular pin", 180, 350),
               (3, "big circular pin", 460, 350))
    names = ("Top of the triangle, #1, is the medium gear. Bottom two: left #2 small square pin, "
             "right #3 big round pin.")
    assert steps(sc, names + " 1, 2, 3.") == [
        ("medium gear", 1), ("small rectangular pin", 2), ("big circular pin", 3)]
    assert steps(sc, names + " Build 3, 1, 2.") == [
        ("big circular pin", 3), ("medium gear", 1), ("small rectangular pin", 2)]


def test_a_placed_name_then_its_id_must_agree() -> None:
    sc = scene((1, "medium circular pin", 200, 200), (2, "big gear", 300, 210),
               (3, "small gear", 250, 300))
    assert steps(sc, "Biggest thing on the table is the big gear, #2. Assemble it.") == [
        ("big gear", 2)]
    assert steps(sc, "Biggest thing on the table is the big gear, #1. Assemble it.") is None


def test_numbers_labelling_parts_and_an_id_range() -> None:
    sc = scene((1, "big gear", 500, 100), (2, "small circular pin", 100, 150),
               (3, "medium gear", 260, 330), (4, "medium circular pin", 560, 400))
    labels = "1 big gear, 2 small circular pin, 3 medium gear, 4 medium circular pin."
    assert steps(sc, f"all four. by number, 1 to 4. {labels}") == [
        ("big gear", 1), ("small circular pin", 2), ("medium gear", 3),
        ("medium circular pin", 4)]
    assert steps(sc, f"all four. by number, 4 to 1. {labels}") == [
        ("medium circular pin", 4), ("medium gear", 3), ("small circular pin", 2),
        ("big gear", 1)]
