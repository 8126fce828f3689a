"""The eight wrong plans of set AB at first contact (exclusions, negations and order rules,
written by a fifth session that never saw the grounder), each fixed or made a question by a
general rule."""

from __future__ import annotations

from tests.grounding.grounding_helpers import scene, steps

ROW5 = scene((1, "small circular pin", 80, 200), (2, "big gear", 190, 210),
             (3, "medium circular pin", 300, 200), (4, "medium gear", 410, 205),
             (5, "small rectangular pin", 530, 200))
COLUMN4 = scene((1, "small rectangular pin", 500, 70), (2, "medium gear", 510, 180),
                (3, "big rectangular pin", 495, 290), (4, "small gear", 505, 400))
FOUR = scene((1, "medium gear", 450, 150), (2, "big rectangular pin", 150, 300),
             (3, "small circular pin", 300, 425), (4, "big gear", 560, 340))


def test_everything_except_a_kind_leaves_out_every_part_of_it() -> None:
    said = ("Left to right the parts are #1 small circular pin, #2 big gear, #3 medium circular "
            "pin, #4 medium gear, #5 small rectangular pin. Assemble everything except the pins, "
            "big gear first.")
    assert steps(ROW5, said) == [("big gear", 2), ("medium gear", 4)]


def test_leave_out_and_skip_are_exclusions_and_from_the_front_backwards_sorts() -> None:
    said = ("Top to bottom: small rectangular pin, medium gear, big rectangular pin, small gear. "
            "Assemble from the front backwards, but leave out #2.")
    assert steps(COLUMN4, said) == [("small gear", 4), ("big rectangular pin", 3),
                                    ("small rectangular pin", 1)]
    assert steps(FOUR, "#2 big rectangular pin, then #3 small circular pin.",
                 "Leave out #3 after all, and add the big gear (#4) at the end.") == [
        ("big rectangular pin", 2), ("big gear", 4)]


def test_an_order_rule_the_grounder_cannot_check_asks() -> None:
    said = ("The part nearest to me is the small gear, the farthest one is the small rectangular "
            "pin. Those two only. Never start with a gear.")
    assert steps(COLUMN4, said) is None
    pair = scene((1, "big circular pin", 300, 120), (2, "medium gear", 310, 360))
    assert steps(pair, "Two parts. The far one is the big circular pin, the near one the medium "
                 "gear. The gear must not go first.") is None


def test_a_kind_first_and_a_count_of_a_kind_are_checked() -> None:
    said = ("The leftmost part is the big rectangular pin. The lowest part is the small circular "
            "pin. Of the two on the right, the upper one is the medium gear and the lower one the "
            "big gear. Assemble all of them: pins first, big rectangular before small circular, "
            "then gears, big gear before medium gear.")
    assert steps(FOUR, said) is None  # the order read mixes the pins with the gears: asked
    assert steps(FOUR, "Assemble the three gears, biggest first: #1 is the medium gear, #4 the "
                 "big gear.") is None
