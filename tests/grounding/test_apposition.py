"""Pieces around one overlay number read as one part (covillm.grounding.apposition)."""

from __future__ import annotations

from covillm.catalog import load_catalog
from covillm.grounding.apposition import join_apposed
from covillm.grounding.grounder import Grounder
from tests.grounding.grounding_helpers import run, scene, steps

SC = scene((1, "big gear", 120, 200), (2, "medium circular pin", 260, 320),
           (3, "small gear", 400, 180), (4, "big rectangular pin", 540, 340))
GROUNDER = Grounder(load_catalog())


def _joined(text: str) -> list[str]:
    clauses = GROUNDER.clauses(text)
    join_apposed(clauses, set())
    return [" ".join(c.tokens) for c, _ in clauses]


def test_the_pieces_around_one_id_are_one_clause() -> None:
    assert _joined("pick the leftmost one, number 1, the big gear, first.") == [
        "pick the left one , id1 , the big gear , first"]
    assert _joined("then the small gear, that's number 3, the one furthest back") == [
        "then the small gear , that is id3 , the one top"]


def test_two_parts_or_two_ids_are_not_one() -> None:
    assert len(_joined("the big gear, number 1, number 3")) == 3
    assert len(_joined("number 1, the big gear, the small gear")) == 3
    assert len(_joined("the gear, number 2, the pin")) == 3  # names that disagree


def test_an_operator_reading_numbers_off_the_overlay() -> None:
    assert steps(SC, "Please pick the leftmost one, number 1, the big gear, first. Then the "
                     "small gear, that's number 3, the one furthest back.") == [
        ("big gear", 1), ("small gear", 3)]
    assert steps(SC, "The small gear, number 3, then the big rectangular pin, number 4, the "
                     "rightmost one.") == [("small gear", 3), ("big rectangular pin", 4)]


def test_a_place_that_contradicts_the_id_is_asked() -> None:
    g = run(SC, "The small gear, number 3, the leftmost one, first, then the big gear, number 1.")
    assert not g.ok and g.question is not None and "part 3" in g.question
