"""LLMPlanner: retries with findings fed back, refusal after garbage, accounting, the factory."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pytest

from covillm.catalog import load_catalog
from covillm.config import PlannerSettings
from covillm.perception.detections import DetectionsFile
from covillm.planning.llm.base import LLMBackend, LLMCall, LLMUnavailableError
from covillm.planning.llm_planner import LLMPlanner, make_llm_planner
from covillm.planning.plan import Clarify, Plan
from covillm.planning.planner import PlanningError
from covillm.planning.prompt import reply_text

CATALOG = load_catalog()
WORDS = ["the big gear is on the left and the small circular pin is on the right; "
         "assemble the big gear, then the small circular pin"]


def scene() -> DetectionsFile:
    k = {"width": 640, "height": 480, "fx": 384.0, "fy": 384.0, "ppx": 320.0, "ppy": 240.0}
    dets = [
        {"id": 1, "pixel": [150, 240], "depth_m": 0.38, "area_px": 2000, "bbox_px": [62, 62],
         "base_m": [0.3, -0.1, 0.02]},
        {"id": 2, "pixel": [450, 240], "depth_m": 0.35, "area_px": 60, "bbox_px": [8, 8],
         "base_m": [0.3, 0.1, 0.05]},
    ]
    return DetectionsFile.model_validate({
        "frame": {"intrinsics": k, "depth_scale": 0.001, "surface_depth_m": 0.40},
        "detections": dets,
    })


class Scripted(LLMBackend):
    """Answers with fixed texts in turn (this stands in for a model, not for hardware)."""

    name = "scripted"

    def __init__(self, texts: Sequence[str]) -> None:
        self.texts = list(texts)
        self.seen: list[list[dict[str, str]]] = []

    def complete(
        self, messages: Sequence[dict[str, str]], schema: dict[str, Any], allowed_ids: Sequence[int]
    ) -> LLMCall:
        self.seen.append([dict(m) for m in messages])
        text = self.texts[min(len(self.seen), len(self.texts)) - 1]
        return LLMCall.from_text(text, latency_s=0.25, prompt_tokens=100, completion_tokens=10)


GOOD = reply_text([("big gear", 1), ("small circular pin", 2)])


def test_valid_reply_becomes_the_validated_plan() -> None:
    backend = Scripted([GOOD])
    out = LLMPlanner(backend, CATALOG, retries=2).plan(scene(), WORDS)
    assert isinstance(out.result, Plan)
    assert [(s.component, s.detection_id, s.target) for s in out.result.steps] == [
        ("big gear", 1, "shaft_big"), ("small circular pin", 2, "round_8")]
    assert out.result.steps[0].pick_base_m == (0.3, -0.1, 0.02)  # from the localization
    assert out.attempts == 1 and out.findings == []
    assert (out.prompt_tokens, out.completion_tokens) == (100, 10)
    assert out.raw == GOOD and out.latency_s >= 0


def test_garbage_is_retried_with_findings_then_refused() -> None:
    backend = Scripted(["I think the gear is number one.", '{"status": "ok"}',
                        reply_text([("big gear", 2), ("small circular pin", 1)])])
    planner = LLMPlanner(backend, CATALOG, retries=2)
    out = planner.plan(scene(), WORDS)
    assert isinstance(out.result, Clarify) and not out.ok
    assert out.attempts == 3 and len(backend.seen) == 3
    assert (out.prompt_tokens, out.completion_tokens) == (300, 30)
    assert [c.latency_s for c in planner.calls] == [0.25, 0.25, 0.25]
    codes = [f.code for f in out.findings]
    assert codes[:2] == ["schema", "schema"] and "cue_mismatch" in codes
    # every retry carries the previous reply and the checker's findings
    second, third = backend.seen[1], backend.seen[2]
    assert second[-2] == {"role": "assistant", "content": "I think the gear is number one."}
    assert second[-1]["role"] == "user" and "[schema]" in second[-1]["content"]
    assert "not valid JSON" in second[-1]["content"]
    assert "[schema]" in third[-1]["content"] and len(third) == len(second) + 2
    assert "safety checks" in out.result.question


def test_retry_can_recover() -> None:
    backend = Scripted([reply_text([("big gear", 1), ("big gear", 2)]), GOOD])
    out = LLMPlanner(backend, CATALOG, retries=1).plan(scene(), WORDS)
    assert isinstance(out.result, Plan) and out.attempts == 2
    assert "duplicate_component" in [f.code for f in out.findings]
    assert "duplicate_component" in backend.seen[1][-1]["content"]


def test_no_retries_means_one_call() -> None:
    backend = Scripted(["nope"])
    out = LLMPlanner(backend, CATALOG, retries=0).plan(scene(), WORDS)
    assert isinstance(out.result, Clarify) and out.attempts == 1 and len(backend.seen) == 1


def test_model_question_is_passed_on() -> None:
    backend = Scripted([reply_text(question="Which part is the small circular pin?")])
    out = LLMPlanner(backend, CATALOG).plan(scene(), WORDS)
    assert out.result == Clarify(question="Which part is the small circular pin?")


def test_blocked_request_refusal_asks_the_grounders_question() -> None:
    backend = Scripted([reply_text([("big gear", 1)])])
    out = LLMPlanner(backend, CATALOG, retries=0).plan(scene(), ["assemble the purple bolt"])
    assert isinstance(out.result, Clarify)
    assert out.cues is not None and out.cues.blocking
    assert out.result.question == " ".join(i.message for i in out.cues.blocking)


def test_no_detections_asks_without_calling() -> None:
    empty = scene().model_copy(update={"detections": []})
    backend = Scripted([GOOD])
    out = LLMPlanner(backend, CATALOG).plan(empty, ["assemble the big gear"])
    assert isinstance(out.result, Clarify) and backend.seen == [] and out.attempts == 0


def test_factory(monkeypatch: pytest.MonkeyPatch, tmp_path: Any) -> None:
    with pytest.raises(PlanningError, match="unknown LLM backend"):
        make_llm_planner("gemini", PlannerSettings(), CATALOG)
    with pytest.raises(LLMUnavailableError, match="not found"):
        make_llm_planner("local", PlannerSettings(local_model_path=str(tmp_path / "x.gguf")),
                         CATALOG)
    with pytest.raises(PlanningError, match="retries"):
        LLMPlanner(Scripted([GOOD]), CATALOG, retries=-1)


def test_a_served_model_sees_the_parsers_reading_a_tuned_one_does_not() -> None:
    served = Scripted([GOOD])
    LLMPlanner(served, CATALOG, retries=0).plan(scene(), WORDS)
    assert "What the rules parser read for sure" in served.seen[0][1]["content"]
    tuned = Scripted([GOOD])
    tuned.reads_cues = False
    LLMPlanner(tuned, CATALOG, retries=0).plan(scene(), WORDS)
    assert "rules parser" not in tuned.seen[0][1]["content"]
