"""Clauses, numbered lists and the counting scope."""

from __future__ import annotations

from covillm.grounding.segment import counting_scope, list_markers, split


def test_counting_scope_gives_bare_ordinals_their_side() -> None:
    words = ("counting from the left : the first is the gear , the last one is the pin . "
             "assemble the last one first")
    got = counting_scope(words.split(" "))
    assert " ".join(got) == ("the first from the left is the gear , the last one from the left "
                             "is the pin . assemble the last one from the left first")


def test_without_a_scope_nothing_changes() -> None:
    words = ["the", "first", "is", "the", "gear", ".", "assemble", "it", "first"]
    assert counting_scope(words) == words


def test_clauses_and_lists() -> None:
    assert [c for c, _ in split(["the", "gear", "is", "left", "and", "the", "pin", "right"])] == [
        ["the", "gear", "is", "left"], ["the", "pin", "right"]]
    assert list_markers(["1", ".", "gear", "2", ".", "pin"])[:2] == ["list1", "gear"]


def test_a_colon_after_an_instruction_for_a_row_parts_the_clauses() -> None:
    got = split(["do", "the", "top", "row", ":",
                 "the", "small", "gear", "is", "the", "left", "one"])
    assert [c for c, _ in got] == [["do", "the", "top", "row"],
                                   ["the", "small", "gear", "is", "the", "left", "one"]]
    # a heading without a verb stays one clause: "Top row: A on the left"
    assert len(split(["top", "row", ":", "the", "small", "gear", "on", "the", "left"])) == 1
