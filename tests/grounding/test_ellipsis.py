"""A kind said once for several parts completes the bare sizes that follow."""

from __future__ import annotations

from covillm.grounding.ellipsis import complete_kinds, names_a_group


def w(text: str) -> list[str]:
    return text.split(" ")


def test_sizes_after_a_plural_kind_take_that_kind() -> None:
    got = complete_kinds(w("all three gear : the small one is top left , the big one top"))
    assert got == w("all three gear : the small gear is top left , the big gear top")


def test_a_bare_size_word_is_completed_too() -> None:
    got = complete_kinds(w("the rectangular pin are both in the bottom row : small on the left"))
    assert got[-6:] == w("small rectangular pin on the left")


def test_sorts_are_not_parts() -> None:
    words = w("the two gear are left : big to small")
    assert complete_kinds(words) == words


def test_no_topic_no_change() -> None:
    words = w("the small gear is left , the big one right")
    assert complete_kinds(words) == words  # "the big one" stays open: no kind said of several


def test_a_kind_named_in_full_ends_the_topic() -> None:
    got = complete_kinds(w("both gear : small left . the big circular pin is right , the big one"))
    assert got[:5] == w("both gear : small gear")
    assert got[-2:] == w("big one")  # after another kind in full, "the big one" is open again


def test_names_a_group() -> None:
    assert names_a_group(w("the rectangular pin are both in the bottom row"))
    assert names_a_group(w("the two gear are on the right"))
    assert not names_a_group(w("the small gear is on the left"))
