"""The questions left once parts are placed (covillm.grounding.unsettled)."""

from __future__ import annotations

from covillm.grounding.cues import IssueCode
from covillm.grounding.language import Mention
from covillm.grounding.locator import Locator
from covillm.grounding.resolve import Fact
from covillm.grounding.unsettled import Unsettled, unsettled


def _state(**kw: object) -> Unsettled:
    base: dict[str, object] = dict(instructed=[], assign={}, facts=[], superseded=set(),
                                   unparsed=[], unparsed_names=set(), has_items=True,
                                   all_parts=False, named_in_order=False, n_detections=3)
    base.update(kw)
    return Unsettled(**base)  # type: ignore[arg-type]


def _never(m: Mention, n: str) -> bool:
    return False


def test_an_instructed_part_with_no_place_is_asked() -> None:
    got = unsettled(_state(instructed=["small gear"]), [], _never, [])
    assert [i.code for i in got] == [IssueCode.UNNAMED_INSTRUCTED]
    assert "did not say where" in got[0].message


def test_a_superseded_place_is_no_contradiction() -> None:
    gone = Fact(Mention(size="small", noun="gear"), Locator(id=2), 0, component="small gear",
                ids=[2])
    got = unsettled(_state(instructed=["small gear"], facts=[gone], superseded={0}), [],
                    _never, [])
    assert [i.code for i in got] == [IssueCode.UNNAMED_INSTRUCTED]  # asked, not skipped
    assert unsettled(_state(instructed=["small gear"], facts=[gone]), [], _never, []) == [
        got[0].__class__(IssueCode.UNNAMED_INSTRUCTED, "Which part is the small gear?")]


def test_more_parts_than_in_view_and_no_instruction() -> None:
    got = unsettled(_state(instructed=["a", "b", "c", "d"],
                           assign={"a": 1, "b": 2, "c": 3, "d": 4}), [], _never, [])
    assert IssueCode.TOO_MANY in [i.code for i in got]
    got = unsettled(_state(has_items=False), [], _never, [])
    assert got[0].code is IssueCode.NO_INSTRUCTION
