"""What a quoted part name can denote."""

from __future__ import annotations

import json

from covillm.catalog import load_catalog
from covillm.finetune import dataset as ds
from covillm.grounding.naming import may_name, named, naming_clauses

CAT = load_catalog()
GEARS = frozenset({"small gear", "medium gear", "big gear"})


def test_a_name_denotes_the_parts_its_words_agree_with() -> None:
    cat = load_catalog()
    assert named("little rund peg", cat) == (frozenset({"small circular pin"}),)  # typo repaired
    assert named("the big cicrular peg", cat) == (frozenset({"big circular pin"}),)
    assert named("cog", cat) == (GEARS,)
    assert named("medum square pin", cat) == (frozenset({"medium rectangular pin"}),)
    assert named("The 20-tooth gear", cat) == (frozenset({"small gear"}),)  # catalog synonym
    assert named("round pin", cat) == (frozenset({"small circular pin", "medium circular pin",
                                                   "big circular pin"}),)
    big = named("the big one", cat)
    assert big == (frozenset({"big gear", "big circular pin", "big rectangular pin"}),)
    assert named("the one at the top", cat) == ()  # a place, not a name
    assert named("3", cat) == ()
    two = named("The one above the rectangular pin: little gear", cat)
    assert two == (frozenset({"small rectangular pin", "medium rectangular pin",
                              "big rectangular pin"}), frozenset({"small gear"}))


def test_may_name() -> None:
    cat = load_catalog()
    assert may_name("little rund peg", "small circular pin", cat)
    assert not may_name("little rund peg", "small gear", cat)
    assert not may_name("rectangular pin", "big gear", cat)
    assert may_name("The one above the rectangular pin: little gear", "small gear", cat)
    assert may_name("The piece on the left", "big gear", cat)  # names nothing: any part


def test_every_gold_quote_names_its_component() -> None:
    cat = load_catalog()
    checked = 0
    for ex in ds.build_dataset(80, seed=7) + [ds.test_example(i, cat) for i in range(20)]:
        gold = json.loads(ex.messages[2]["content"])
        for entry in gold.get("parts", []) + gold.get("steps", []):
            if "said" in entry:
                checked += 1
                assert may_name(entry["said"], entry["component"], cat), entry
    assert checked > 300


def test_the_clauses_that_name_a_part() -> None:
    words = "The one on the left is a cog. Start with it, then the small pin, then the top one."
    assert [words[b:e] for b, e in naming_clauses(words, CAT)] == [
        "The one on the left is a cog", "the small pin"]
