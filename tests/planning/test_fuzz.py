"""A fast share of the fuzzing (``bench/fuzz.py`` runs the counted ≥ 10,000 / ≥ 1,000 sweep)."""

from __future__ import annotations

import random
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covillm.catalog import load_catalog
from covillm.errors import CovillmError
from covillm.planning.llm_planner import LLMPlanner
from covillm.planning.planner import RulesPlanner
from tests.planning.fuzz_cases import (
    CATEGORIES,
    OneReply,
    fuzz_cli,
    fuzz_replies,
    fuzz_texts,
    scenes,
    violations,
)

CATALOG = load_catalog()
POOL = scenes(random.Random(5), CATALOG, 3)


def test_generated_replies_never_leave_the_scene() -> None:
    c = fuzz_replies(300, seed=1, n_scenes=4)
    assert c.total == 300 and (c.violations, c.tracebacks) == (0, 0), c.examples
    assert set(c.by_category) == set(CATEGORIES)
    assert c.plans >= c.by_category["valid"] * 0.9  # the right replies do become plans


def test_generated_operator_texts_never_leave_the_scene() -> None:
    c = fuzz_texts(200, seed=2, n_scenes=4)
    assert c.total == 200 and (c.violations, c.tracebacks) == (0, 0), c.examples
    assert c.plans > 0 and c.clarify > 0


def test_plan_command_on_generated_texts(tmp_path: Path) -> None:
    c = fuzz_cli(40, tmp_path, seed=3, n_scenes=2)
    assert c.total == 40 and (c.violations, c.tracebacks) == (0, 0), c.examples


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(max_size=400), st.integers(0, len(POOL) - 1))
def test_any_reply_text(text: str, k: int) -> None:
    sc, words, _ = POOL[k]
    backend = OneReply()
    backend.text = text
    result = LLMPlanner(backend, CATALOG, retries=0).plan(sc.detections, words).result
    assert violations(result, sc.detections, CATALOG) == []


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(min_size=1, max_size=300), st.integers(0, len(POOL) - 1))
def test_any_operator_text(text: str, k: int) -> None:
    sc = POOL[k][0]
    try:
        result = RulesPlanner(CATALOG).plan(sc.detections, [text]).result
    except CovillmError:
        return
    assert violations(result, sc.detections, CATALOG) == []
