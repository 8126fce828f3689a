"""Readings added after sets AY and AZ (orders said as constraints, overlay numbers)."""

from __future__ import annotations

from tests.grounding.grounding_helpers import run, scene, steps

SC = scene((1, "big gear", 100, 100), (2, "medium circular pin", 540, 100),
           (3, "small rectangular pin", 320, 240), (4, "medium gear", 100, 400),
           (5, "big rectangular pin", 540, 400))


def test_a_count_after_those_is_no_part_number() -> None:
    assert steps(SC, "big gear top left, then the small rect pin in the centre. just those 2 "
                     "pls") == [("big gear", 1), ("small rectangular pin", 3)]


def test_the_two_ends_said_put_the_one_other_named_part_between() -> None:
    said = ("Three parts: the big gear top left, the small rectangular pin in the centre and the "
            "big rectangular pin bottom right. Start with the small rectangular pin; the big gear "
            "goes last.")
    assert steps(SC, said) == [("small rectangular pin", 3), ("big rectangular pin", 5),
                               ("big gear", 1)]
    assert steps(SC, "Finish with the big gear at the top left. Start with the small rect pin in "
                     "the centre. The big rect pin bottom right goes in between.") == [
        ("small rectangular pin", 3), ("big rectangular pin", 5), ("big gear", 1)]
    # two more parts named: their order between the ends is asked
    g = run(SC, "The medium gear is bottom left and the medium circular pin is top right. " + said)
    assert not g.ok and "between" in (g.question or "")


def test_additions_and_corrections_said_in_one_message() -> None:
    assert steps(SC, "Start with the big gear top left, then the medium gear bottom left.",
                 "Correction: the small rect pin in the centre, not the medium gear. And add the "
                 "big rect pin bottom right at the end.") == [
        ("big gear", 1), ("small rectangular pin", 3), ("big rectangular pin", 5)]


def test_swap_one_with_a_part_not_in_the_order_is_asked() -> None:
    assert not run(SC, "#1 big gear then #4 medium gear", "no wait, swap one of them with the "
                   "big pin").ok


def test_sequence_said_to_matter_and_both_of_one_name() -> None:
    assert not run(SC, "Small rect pin in the centre and the big gear top left. Sequence is "
                       "important, I will send it later.").ok
    two = scene((1, "big rectangular pin", 120, 120), (2, "big rectangular pin", 520, 360),
                (3, "medium gear", 520, 120))
    g = run(two, "Both big rectangular pins: the one at the top left before the one at the "
                 "bottom right. The medium gear, top right, goes between them.")
    assert not g.ok and "holds one big rectangular pin" in (g.question or "")


def test_the_larger_of_these_two_pins() -> None:
    sc = scene((1, "big gear", 320, 240), (2, "small circular pin", 320, 100),
               (3, "medium circular pin", 480, 240))
    assert steps(sc, "The big gear is the part in the middle. The small circular pin is directly "
                     "behind it, and the medium circular pin is directly to its right. Assemble "
                     "the larger of these two pins first, and then the smaller one.") == [
        ("medium circular pin", 3), ("small circular pin", 2)]


def test_a_number_in_brackets_after_a_name_is_its_id() -> None:
    assert steps(SC, "big gear (1) first, then the medium gear (4)") == [
        ("big gear", 1), ("medium gear", 4)]
    assert steps(SC, "small rect pin (3) only") == [("small rectangular pin", 3)]


def test_an_order_said_only_as_constraints_is_the_one_order_that_keeps_them() -> None:
    from covillm.grounding.ends import keeps, solved
    assert solved(["a", "b", "c"], [("c", "a", True)], {"b"}, set()) == [["b", "c", "a"]]
    assert keeps(["a", "b"], [("a", "b", False)]) and not keeps(["b", "a"], [("a", "b", False)])
    assert len(solved(["a", "b", "c"], [("a", "b", False)], set(), set())) == 2  # not fixed
    # "right after" is next, not the right-hand side
    assert steps(SC, "Put the small rect pin in the centre in first. The medium gear, bottom "
                     "left, goes right after the small rect pin, and the big rect pin, bottom "
                     "right, comes after the medium gear.") == [
        ("small rectangular pin", 3), ("medium gear", 4), ("big rectangular pin", 5)]
    assert steps(SC, "Use the medium gear at the bottom left and the big gear at the top left. "
                     "The big gear has to go in before the medium gear.") == [
        ("big gear", 1), ("medium gear", 4)]


def test_an_inline_numbered_list_is_no_label_after_a_name() -> None:
    # "1. small gear 2. big gear": the 2 numbers the next step, it does not label the gear
    assert steps(SC, "Top left: big gear. Bottom left: medium gear.\nOrder: 1. medium gear "
                     "2. big gear") == [("medium gear", 4), ("big gear", 1)]
    assert steps(SC, "the medium gear 4 first, then the big gear 1") == [
        ("medium gear", 4), ("big gear", 1)]
