"""The LLM planner: prompt → backend → PlannerReply → the validator, with findings fed back.

Per request (``plan(detections, messages)``):

1. the grounder reads the words once (its cues are what the validator checks replies against);
2. the prompt (:func:`~covillm.planning.prompt.build_messages`) and the strict reply schema
   (:func:`~covillm.planning.prompt.reply_schema`, ids and components as enums) go to the backend;
3. the reply text is validated (:func:`~covillm.planning.validate.validate`). No findings: the
   plan (or the model's own question) is the result. Findings: the reply and the findings, as a
   user message, are appended to the chat and the model answers again, up to ``retries`` times;
4. still rejected: a :class:`~covillm.planning.plan.Clarify` for the operator.

An ok plan is only ever the validator's plan. A timeout becomes a Clarify that says so; a backend
that cannot be used at all (no key, no server, no model) raises :class:`PlanningError`. Latency is
the wall time of the whole request; tokens are summed over every call (:attr:`LLMPlanner.calls`
keeps each call of the last request).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence

from covillm.catalog import Catalog
from covillm.config import PlannerSettings
from covillm.grounding.cues import Cues
from covillm.grounding.grounder import ground
from covillm.perception.detections import DetectionsFile
from covillm.planning.llm.base import LLMBackend, LLMCall, LLMTimeoutError
from covillm.planning.plan import Clarify, Plan
from covillm.planning.planner import Planner, PlanningError, PlanOutcome, _check_messages
from covillm.planning.prompt import build_messages, reply_schema
from covillm.planning.validate import Finding, ValidationResult, validate

RETRY_TEMPLATE = (
    "Your reply was rejected by the plan checker:\n{feedback}\n"
    "Answer again with one corrected JSON object only."
)


def retry_message(result: ValidationResult) -> dict[str, str]:
    """The user message that feeds the validator's findings back to the model."""
    return {"role": "user", "content": RETRY_TEMPLATE.format(feedback=result.feedback())}


def refusal(cues: Cues, findings: Sequence[Finding]) -> Clarify:
    """The question for the operator when no reply passed the checks."""
    if cues.blocking:
        return Clarify(question=" ".join(i.message for i in cues.blocking))
    reasons = "; ".join(sorted({f.code.replace("_", " ") for f in findings})) or "no usable reply"
    return Clarify(
        question=(
            "I could not build a plan that passes the safety checks "
            f"({reasons}). Please say again which detected part is which component, "
            "e.g. 'the leftmost part is the small gear', and in which order to assemble them."
        )
    )


class LLMPlanner(Planner):
    """A chat model as planner; every reply passes the validator before it can become a plan."""

    def __init__(
        self, backend: LLMBackend, catalog: Catalog, retries: int = 2, name: str | None = None
    ) -> None:
        if retries < 0:
            raise PlanningError(f"retries must be >= 0, got {retries}")
        self.backend = backend
        self.catalog = catalog
        self.retries = retries
        self.name = name or backend.name
        self.calls: list[LLMCall] = []

    def plan(self, detections: DetectionsFile, messages: Sequence[str]) -> PlanOutcome:
        t0 = time.perf_counter()
        msgs = _check_messages(messages)
        cues = ground(detections, msgs, self.catalog).cues
        self.calls = []
        if not detections.detections:
            return PlanOutcome(
                result=Clarify(question="No parts were localized; rescan the workspace first."),
                planner=self.name,
                attempts=0,
                cues=cues,
                latency_s=time.perf_counter() - t0,
            )
        ids = [d.id for d in detections.detections]
        schema = reply_schema(ids, self.catalog)
        chat = build_messages(detections, msgs, self.catalog,
                              cues=cues if self.backend.reads_cues else None)
        findings: list[Finding] = []
        outcome = PlanOutcome(result=Clarify(question=""), planner=self.name, attempts=0, cues=cues)
        result: Plan | Clarify | None = None
        for _ in range(self.retries + 1):
            outcome.attempts += 1
            try:
                call = self.backend.complete(chat, schema, ids)
            except LLMTimeoutError as exc:
                result = Clarify(question=f"The planner model timed out ({exc}); please retry.")
                findings.append(Finding("timeout", str(exc)))
                break
            self.calls.append(call)
            outcome.exchanges.append(
                {
                    "messages": list(chat),
                    "reply": call.text,
                    "latency_s": call.latency_s,
                    "model": call.model,
                    "mode": call.mode,
                }
            )
            outcome.raw = call.text
            outcome.prompt_tokens += call.prompt_tokens
            outcome.completion_tokens += call.completion_tokens
            checked = validate(call.text, detections, msgs, self.catalog, cues=cues)
            outcome.reply = checked.reply
            if checked.ok:
                result = checked.plan if checked.plan is not None else checked.clarify
                break
            findings.extend(checked.findings)
            chat = [*chat, {"role": "assistant", "content": call.text}, retry_message(checked)]
        outcome.result = result if result is not None else refusal(cues, findings)
        outcome.findings = findings
        outcome.latency_s = time.perf_counter() - t0
        return outcome


def make_backend(name: str, settings: PlannerSettings) -> LLMBackend:
    """``openai`` (API or ``base_url`` server) or ``local`` (embedded GGUF)."""
    if name == "openai":
        from covillm.planning.llm.openai_backend import OpenAIBackend

        return OpenAIBackend(
            model=settings.openai_model, base_url=settings.base_url, timeout_s=settings.timeout_s
        )
    if name == "local":
        from covillm.planning.llm.embedded import EmbeddedBackend

        return EmbeddedBackend(model_path=settings.local_model_path, timeout_s=settings.timeout_s)
    raise PlanningError(f"unknown LLM backend {name!r}; choose openai or local")


def make_llm_planner(name: str, settings: PlannerSettings, catalog: Catalog) -> LLMPlanner:
    """The LLM planner for ``openai`` | ``local`` | ``auto`` (auto: a server or key → openai)."""
    if name == "auto":
        name = "openai" if settings.base_url or os.environ.get("OPENAI_API_KEY") else "local"
    return LLMPlanner(make_backend(name, settings), catalog, retries=settings.retries, name=name)
