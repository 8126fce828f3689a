"""The paper's products (Table 1): which parts each case study assembles, in assembly order.

``data/products.toml`` holds them; :func:`get_product` picks one by case and product number.
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from covillm.catalog import load_catalog
from covillm.errors import ConfigError, InputError


class Product(BaseModel):
    """One product of one case study; ``parts`` are canonical catalog names in assembly order."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    case: int = Field(ge=1)
    product: int = Field(ge=1)
    parts: tuple[str, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _known_parts(self) -> Product:
        names = load_catalog().names()
        for name in self.parts:
            if name not in names:
                raise ValueError(f"unknown part {name!r}")
        if len(set(self.parts)) != len(self.parts):
            raise ValueError("a product uses each part once")
        return self

    @property
    def label(self) -> str:
        return f"case {self.case} P{self.product}"


class _Products(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    product: tuple[Product, ...]


@lru_cache(maxsize=1)
def load_products() -> tuple[Product, ...]:
    """Every product of Table 1, in file order."""
    ref = resources.files("covillm") / "data" / "products.toml"
    try:
        return _Products.model_validate(tomllib.loads(ref.read_text())).product
    except (tomllib.TOMLDecodeError, ValidationError) as exc:
        raise ConfigError(f"data/products.toml is invalid: {exc}") from exc


def get_product(case: int, product: int) -> Product:
    """The product ``P<product>`` of case ``<case>``; :class:`InputError` if there is none."""
    for p in load_products():
        if (p.case, p.product) == (case, product):
            return p
    cases = sorted({p.case for p in load_products()})
    in_case = sorted(p.product for p in load_products() if p.case == case)
    if not in_case:
        raise InputError(f"no case {case} in Table 1 (cases: {', '.join(map(str, cases))})")
    raise InputError(
        f"no product P{product} in case {case} (products: "
        + ", ".join(f"P{n}" for n in in_case)
        + ")"
    )
