"""Several parts that share one name (resolve.sharing, groups.shared_count, unsettled.one_slot)."""

from __future__ import annotations

from covillm.grounding.groups import shared_count
from covillm.grounding.language import Mention
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

SC = scene((1, "small gear", 100, 150), (2, "small gear", 100, 300), (3, "big gear", 330, 240),
           (4, "medium circular pin", 550, 420))


def _clause(text: str):  # type: ignore[no-untyped-def]
    from covillm.grounding.grounder import Grounder
    return Grounder(CATALOG).clauses(text)[0][0]


def test_a_count_and_a_plural_name_say_several_parts_share_it() -> None:
    gear = Mention(size="small", noun="gear")
    assert shared_count(_clause("the two on the left are small gears"), gear, "small gear") == 2
    assert shared_count(_clause("there are two small gears at the back"), gear,
                        "small gear") == 2
    # a kind heading its parts, or one part among others, is no shared name
    assert shared_count(_clause("all three gears: the small one is top left"), gear,
                        "small gear") is None
    assert shared_count(_clause("the small gear between the two gears"), gear,
                        "small gear") is None


def test_a_place_said_for_a_shared_name_picks_among_its_parts() -> None:
    # "the lower small gear" is part 2, not the lowest part in view (4)
    assert steps(SC, "the two on the left are small gears, the big gear is in the middle. "
                     "assemble the big gear then the lower small gear") == [
        ("big gear", 3), ("small gear", 2)]
    assert steps(SC, "there are two small gears on the left. assemble the upper small gear") == [
        ("small gear", 1)]


def test_the_board_holds_one_part_of_a_name_so_asked_which() -> None:
    for ask in ("assemble the small gear", "assemble both small gears"):
        g = run(SC, f"the two on the left are small gears. {ask}")
        assert not g.ok and "holds one small gear" in (g.question or "")


def test_a_shared_name_must_fit_every_part_said_to_share_it() -> None:
    g = run(SC, "the two on the left are big gears. assemble the upper big gear")
    assert not g.ok and "does not fit" in (g.question or "")


def test_the_one_closer_to_a_part_is_the_nearer_of_those_sharing_a_name() -> None:
    sc = scene((1, "small gear", 250, 200), (2, "small gear", 390, 200),
               (3, "medium rectangular pin", 320, 330), (4, "big circular pin", 560, 60))
    assert steps(sc, "two small gears next to each other in the middle. the part alone in the "
                     "top right corner is a big circular pin; assemble it, then the small gear "
                     "closer to it") == [("big circular pin", 4), ("small gear", 2)]
