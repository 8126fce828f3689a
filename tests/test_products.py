"""The paper's Table 1 products."""

from __future__ import annotations

import pytest

from covillm.errors import InputError
from covillm.products import get_product, load_products


def test_table_1_has_three_cases_of_three_products() -> None:
    products = load_products()
    assert sorted((p.case, p.product) for p in products) == [
        (c, n) for c in (1, 2, 3) for n in (1, 2, 3)
    ]
    assert [len(p.parts) for p in products if p.case == 3] == [4, 4, 4]


def test_parts_keep_the_assembly_order() -> None:
    assert get_product(2, 3).parts == ("medium gear", "medium circular pin", "small gear")
    assert get_product(3, 2).parts[0] == "big circular pin"
    assert get_product(1, 1).label == "case 1 P1"


def test_unknown_case_or_product_is_one_clear_line() -> None:
    with pytest.raises(InputError, match="no product P4 in case 1"):
        get_product(1, 4)
    with pytest.raises(InputError, match="no case 9"):
        get_product(9, 1)
