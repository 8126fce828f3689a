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


def test_speech_without_punctuation_ends_an_item_after_its_place() -> None:
    def clauses(text: str) -> list[str]:
        return [" ".join(c) for c, _ in split(text.split(" "))]

    # the name came first, so its place ends the item
    assert clauses("so small gear bottom right medium gear top left") == [
        "so small gear bottom right", "medium gear top left"]
    # a place said before the name opens the next item
    assert clauses("the big gear top right is the medium gear") == [
        "the big gear", "top right is the medium gear"]
    # "so" between two statements parts them; "the gear is small" is one clause
    assert clauses("all the gear smallest to biggest so small gear") == [
        "all the gear smallest to biggest", "so small gear"]
    assert clauses("the gear is small") == ["the gear is small"]
