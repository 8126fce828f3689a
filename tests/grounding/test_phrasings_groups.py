"""Phrasings left asked on sets O–R, fixed as general rules before sets S and T were scored:
a part by itself, a side heading before a colon, "the right-hand pair", "in reverse order", and a
sentence that only says how the parts lie."""

from __future__ import annotations

from covillm.grounding.language import Isolated, describe
from covillm.grounding.segment import split
from covillm.grounding.tokens import ALONE, tokenize
from covillm.grounding.vocabulary import vocabulary_for
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

CLUSTER = scene((1, "small circular pin", 100, 200), (2, "medium circular pin", 180, 260),
                (3, "small gear", 120, 330), (4, "big gear", 560, 250))
COLUMNS = scene((1, "big circular pin", 100, 100), (2, "small rectangular pin", 110, 240),
                (3, "medium gear", 105, 380), (4, "small gear", 500, 160),
                (5, "medium rectangular pin", 510, 330))
GRID = scene((1, "medium gear", 110, 130), (2, "big circular pin", 320, 120),
             (3, "small rectangular pin", 530, 135), (4, "small gear", 100, 360),
             (5, "medium rectangular pin", 330, 370), (6, "small circular pin", 540, 355))
TRIANGLE = scene((1, "big gear", 120, 120), (2, "medium gear", 520, 120),
                 (3, "small circular pin", 320, 400))


def _tokens(text: str) -> list[str]:
    return tokenize(text, vocabulary_for(CATALOG))


def test_words_for_a_part_by_itself_are_one_token() -> None:
    for said in ("the one by itself", "the part on its own", "the lone part",
                 "the part farthest from the others", "the one far away from the rest",
                 "the part all alone", "the part furthest from the other parts"):
        assert ALONE in _tokens(said), said
    assert ALONE not in _tokens("everything apart from the gear")
    assert ALONE not in _tokens("the part farthest to the left")


def test_the_part_by_itself_is_the_one_farthest_from_its_neighbours() -> None:
    said = ("There's a cluster of three on the left and one part by itself on the right. The one "
            "by itself is the big gear. Assemble it.")
    assert steps(CLUSTER, said) == [("big gear", 4)]
    said = ("The big gear is the part farthest from the others. The part closest to the big gear "
            "is the medium circular pin. Assemble the pin, then the gear.")
    assert steps(CLUSTER, said) == [("medium circular pin", 2), ("big gear", 4)]
    assert run(CLUSTER, "The big gear is the part farthest from the others.").cues.assignments[
        "big gear"] == 4


def test_no_part_by_itself_in_an_even_layout_asks() -> None:
    assert steps(GRID, "The one by itself is the medium gear. Assemble it.") is None


def test_a_side_heading_before_a_colon_is_that_sides_line() -> None:
    clauses = split(_tokens("On the left: big pin at the top, gear below"))
    assert clauses[0] == (["the", "left", "column"], ".")
    counted = split(_tokens("On the left there are three parts: big pin at the top, gear below"))
    assert counted[0][0][-2:] == ["three", "part"]  # a counted group: its own clause
    assert counted[1][0][:2] == ["big", "pin"]
    assert split(_tokens("Left: small rectangular pin / right: small gear"))[0][0][0] == "left"
    said = ("On the left there are three parts stacked: big round pin at the top, small "
            "rectangular pin in the middle, medium gear at the bottom. On the right two: small "
            "gear on top, medium rectangular pin below. Assemble the right-hand pair first, top "
            "to bottom, then the left-hand column from bottom to top.")
    assert steps(COLUMNS, said) == [("small gear", 4), ("medium rectangular pin", 5),
                                    ("medium gear", 3), ("small rectangular pin", 2),
                                    ("big circular pin", 1)]
    said = ("The gears are on the left: the medium one at the top, the small one at the bottom. "
            "Assemble the smaller gear first, then the bigger one.")
    assert steps(GRID, said) == [("small gear", 4), ("medium gear", 1)]


def test_a_place_and_its_part_after_a_colon_is_no_heading() -> None:
    said = "The lowest part: medium gear, the topmost part: small circular pin. Assemble both."
    sc = scene((1, "medium gear", 300, 400), (2, "small circular pin", 320, 100))
    assert steps(sc, said) == [("medium gear", 1), ("small circular pin", 2)]


def test_reverse_order_reverses_the_order_the_parts_were_named() -> None:
    said = ("The big gear is the leftmost, the medium gear the rightmost, the small circular pin "
            "the lowest. Assemble in reverse order.")
    assert steps(TRIANGLE, said) == [("small circular pin", 3), ("medium gear", 2),
                                     ("big gear", 1)]


def test_isolated_selector_describes_itself() -> None:
    assert describe(Isolated()) == "the part by itself"
