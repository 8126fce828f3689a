"""What one clause is, from its tokens (covillm.grounding.clause_kinds)."""

from __future__ import annotations

from covillm.grounding.clause_kinds import bare_step, corrects, dismissal, object_it


def test_corrections_dismissals_and_checks() -> None:
    assert corrects(["sorry", "i", "mean", "bottom", "left"])
    assert dismissal(["the", "other", "two", "are", "not", "needed"])
    assert dismissal(["verify", "seating"])
    assert not dismissal(["verify", "the", "gear"])  # names a part: not only a check


def test_bare_steps_and_an_object_it() -> None:
    assert bare_step(["install", "second"], None)
    assert bare_step(["first"], None)
    assert not bare_step(["first"], (None, ","))  # type: ignore[arg-type]  # "First, the gear"
    assert object_it(["after", "the", "medium", "gear", "put", "it"])
    assert not object_it(["the", "gear", "it", "is"])
