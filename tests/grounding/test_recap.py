"""A recap at the end of a message (covillm.grounding.recap): a check, not more instructions."""

from __future__ import annotations

from covillm.grounding.language import Mention
from covillm.grounding.recap import confirms, without_recaps
from tests.grounding.grounding_helpers import run, scene, steps

SC = scene((1, "big gear", 120, 200), (2, "medium circular pin", 260, 320),
           (3, "small gear", 400, 180), (4, "big rectangular pin", 540, 340))


def _fits(m: Mention, name: str) -> bool:
    return m.noun in name and (m.size is None or name.startswith(m.size))


def test_a_recap_is_a_so_sentence_after_another() -> None:
    assert without_recaps("Take #2, then #4. So that's 2 then 4, right?") == (
        "Take #2, then #4.", ["that's 2 then 4, right?"])
    assert without_recaps("So the gear goes first.") == ("So the gear goes first.", [])
    # a "so" sentence that says where a part lies adds to the words
    assert without_recaps("The gear first. So the pin, top left.", lambda _: True) == (
        "The gear first. So the pin, top left.", [])


def test_confirms_step_for_step() -> None:
    plan = [("big gear", 1), ("small gear", 3)]
    assert confirms([1, 3], [], plan, _fits) is True
    assert confirms([3, 1], [], plan, _fits) is False
    assert confirms([1, 3, 4], [], plan, _fits) is False
    assert confirms([], [Mention(size="big", noun="gear"), Mention(noun="gear")], plan, _fits)
    assert confirms([], [Mention(size="small", noun="gear"), Mention(size="big", noun="gear")],
                    plan, _fits) is False
    assert confirms([], [Mention(noun="gear")], plan, _fits) is None  # too few to check
    assert confirms([], [], plan, _fits) is None


def test_a_recap_that_agrees_names_no_part_twice() -> None:
    assert steps(SC, "Number 2, the medium circular pin, then the big rectangular pin, number 4. "
                     "So that's 2 then 4, right?") == [
        ("medium circular pin", 2), ("big rectangular pin", 4)]
    assert steps(SC, "The small gear is part 3 and the big gear part 1. The big gear first, "
                     "then the small gear. So big then small, right?") == [
        ("big gear", 1), ("small gear", 3)]


def test_a_recap_that_disagrees_is_asked() -> None:
    g = run(SC, "The small gear is part 3 and the big gear part 1. The big gear first, then "
                "the small gear. So 3 then 1, right?")
    assert not g.ok and "summed up" in (g.question or "")


def test_an_earlier_recap_is_checked_against_its_own_message() -> None:
    assert steps(SC, "Please take number 2, the medium circular pin. So just the pin, right?",
                 "Also the big gear after it, number 1. So pin, then gear.") == [
        ("medium circular pin", 2), ("big gear", 1)]
