"""Planners: operator words + detections → a validated plan or a question.

Every planner implements ``plan(detections, messages) -> PlanOutcome``; ``messages`` are all the
operator said so far (first request, then each answer), merged by the grounder so that a later
message overrides what an earlier one said about the same part or detection.

- ``rules``: the deterministic grounder, then the validator; offline, milliseconds.
- ``openai`` / ``local``: an LLM (``covillm.planning.llm_planner``), every reply validated.
- ``auto``: rules first. Only when the rules planner asks back because it did not *understand*
  some words (not because the request is impossible: an unknown part, a contradiction, an
  ambiguity, a cue that points at nothing, no instruction) and an LLM can be built, the LLM is
  asked; its reply passes the same validator, else the rules planner's question stands.
"""

from __future__ import annotations

import os
import time
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field

from covillm.catalog import Catalog, load_catalog
from covillm.config import PlannerSettings
from covillm.errors import CovillmError
from covillm.grounding.cues import Cues
from covillm.grounding.grounder import ground
from covillm.perception.detections import DetectionsFile
from covillm.planning.plan import Clarify, Plan, PlannerReply, ReplyStep
from covillm.planning.validate import Finding, validate


class PlanningError(CovillmError):
    """A planner cannot be built or reached (missing backend, no key, no server)."""


@dataclass
class PlanOutcome:
    """A planner's answer with everything needed to judge and log it."""

    result: Plan | Clarify
    planner: str
    reply: PlannerReply | None = None
    raw: str | None = None
    findings: list[Finding] = field(default_factory=list)
    latency_s: float = 0.0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    attempts: int = 1
    cues: Cues | None = None
    exchanges: list[dict[str, object]] = field(default_factory=list)
    """Per model call: the chat messages sent and the raw reply (empty for the rules planner)."""

    @property
    def ok(self) -> bool:
        return isinstance(self.result, Plan)

    def to_json(self) -> dict[str, object]:
        """The CLI's JSON: ``{"status": "ok", "steps": [...]}`` or ``{"status": "clarify", ..}``."""
        return self.result.model_dump(mode="json")


class Planner(ABC):
    """Turns detections and the operator's messages into a validated plan or a question."""

    name: str = "planner"

    @abstractmethod
    def plan(self, detections: DetectionsFile, messages: Sequence[str]) -> PlanOutcome:
        """Plan for ``detections`` from everything the operator said so far."""


MAX_MESSAGE_CHARS = 4000
"""Longest operator message planned (about 600 words); longer ones are refused at once, since
grounding time grows with length and no instruction to the cell needs more."""


def _check_messages(messages: Sequence[str]) -> list[str]:
    from covillm.grounding.cues import GroundingError

    if isinstance(messages, str):
        messages = [messages]
    out = [m for m in messages if m.strip()]
    if not out:
        raise GroundingError("no operator message given: say which part is which and what to do")
    for m in out:
        if len(m) > MAX_MESSAGE_CHARS:
            raise GroundingError(
                f"an operator message is {len(m)} characters long; say it in at most "
                f"{MAX_MESSAGE_CHARS}"
            )
    return out


class RulesPlanner(Planner):
    """The deterministic grounder composed with the validator."""

    name = "rules"

    def __init__(self, catalog: Catalog | None = None) -> None:
        self.catalog = catalog or load_catalog()

    def plan(self, detections: DetectionsFile, messages: Sequence[str]) -> PlanOutcome:
        t0 = time.perf_counter()
        msgs = _check_messages(messages)
        g = ground(detections, msgs, self.catalog)
        if g.question is not None:
            reply = PlannerReply(status="clarify", steps=[], question=g.question)
        else:
            reply = PlannerReply(
                status="ok",
                steps=[ReplyStep(component=c, detection_id=d) for c, d in g.steps],
                question="",
            )
        v = validate(reply, detections, msgs, self.catalog, cues=g.cues)
        result: Plan | Clarify
        if v.plan is not None:
            result = v.plan
        elif v.clarify is not None:
            result = v.clarify
        else:  # the grounder's own plan broke a rule: never execute, say why
            result = Clarify(
                question="I could not build a safe plan: "
                + "; ".join(f.message for f in v.findings)
            )
        return PlanOutcome(
            result=result,
            planner=self.name,
            reply=reply,
            raw=reply.model_dump_json(),
            findings=v.findings,
            latency_s=time.perf_counter() - t0,
            cues=g.cues,
        )


class AutoPlanner(Planner):
    """Rules first; an LLM only for words the rules did not understand (see module docstring)."""

    name = "auto"

    def __init__(self, rules: RulesPlanner, llm_factory: object) -> None:
        self.rules = rules
        self._llm_factory = llm_factory
        self._llm: Planner | None = None
        self.note: str | None = None

    def _get_llm(self) -> Planner | None:
        if self._llm is None and self.note is None:
            try:
                self._llm = self._llm_factory()  # type: ignore[operator]
            except PlanningError as exc:
                self.note = f"no LLM for auto mode: {exc}"
        return self._llm

    def plan(self, detections: DetectionsFile, messages: Sequence[str]) -> PlanOutcome:
        first = self.rules.plan(detections, messages)
        if first.ok or first.cues is None or first.cues.blocking:
            first.planner = self.name
            return first
        llm = self._get_llm()
        if llm is None:
            first.planner = self.name
            return first
        second = llm.plan(detections, messages)
        second.latency_s += first.latency_s
        if second.ok:
            second.planner = f"{self.name}:{llm.name}"
            return second
        first.planner = self.name
        first.latency_s = second.latency_s
        first.prompt_tokens = second.prompt_tokens
        first.completion_tokens = second.completion_tokens
        first.findings = first.findings + second.findings
        return first


def _llm(name: str, settings: PlannerSettings, catalog: Catalog) -> Planner:
    try:
        from covillm.planning import llm_planner
    except ImportError as exc:
        raise PlanningError(
            f"planner {name!r} needs covillm.planning.llm_planner, which is not available ({exc})"
        ) from exc
    return llm_planner.make_llm_planner(name, settings, catalog)


def _auto_backend(settings: PlannerSettings) -> str:
    """``openai`` when a server or key is configured, else the embedded ``local`` model."""
    if settings.base_url or os.environ.get("OPENAI_API_KEY"):
        return "openai"
    return "local"


def make_planner(
    name: str | None = None,
    settings: PlannerSettings | None = None,
    catalog: Catalog | None = None,
) -> Planner:
    """Build ``rules`` | ``openai`` | ``local`` | ``auto`` (default: ``settings.planner``)."""
    settings = settings or PlannerSettings()
    catalog = catalog or load_catalog()
    name = name or settings.planner
    if name == "rules":
        return RulesPlanner(catalog)
    if name in ("openai", "local"):
        return _llm(name, settings, catalog)
    if name == "local-ft":
        from covillm.finetune.ft_backend import make_ft_planner

        return make_ft_planner(settings, catalog)
    if name == "local-ft-gguf":
        from covillm.planning.llm.gguf_ft import make_gguf_ft_planner

        return make_gguf_ft_planner(settings, catalog)
    if name == "auto":
        backend = _auto_backend(settings)
        return AutoPlanner(RulesPlanner(catalog), lambda: _llm(backend, settings, catalog))
    raise PlanningError(f"unknown planner {name!r}; choose rules, openai, local, local-ft, "
                        "local-ft-gguf or auto")
