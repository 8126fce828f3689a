import pytest

from covillm.catalog import load_catalog


def test_nine_parts_each_with_a_board_slot() -> None:
    cat = load_catalog()
    assert len(cat.parts) == 9
    slots = {s.name for s in cat.slots}
    assert {p.slot for p in cat.parts} <= slots
    assert len({p.slot for p in cat.parts}) == 9


def test_sizes_follow_project_convention() -> None:
    cat = load_catalog()
    assert cat.get("small circular pin").diameter == pytest.approx(0.008)
    assert cat.get("big circular pin").diameter == pytest.approx(0.016)
    assert cat.get("medium rectangular pin").section == pytest.approx((0.012, 0.008))
    assert cat.get("big gear").teeth == 60
    for p in cat.parts:
        assert 0 < p.grasp_width <= 0.084


def test_synonyms_and_unknown() -> None:
    cat = load_catalog()
    assert cat.get("Large  Gear").name == "big gear"
    assert cat.slot_of("small round pin").name == "round_8"
    with pytest.raises(KeyError):
        cat.get("hex bolt")


def test_hole_clearance_positive() -> None:
    cat = load_catalog()
    for p in cat.parts:
        slot = cat.slot_of(p)
        if p.category == "circular pin":
            assert slot.diameter is not None and p.diameter is not None
            assert 0 < slot.diameter - p.diameter < 0.001
        if p.category == "rectangular pin":
            assert slot.section is not None and p.section is not None
            assert all(0 < s - q < 0.001 for s, q in zip(slot.section, p.section, strict=True))
