"""The LLM backend interface: one chat completion constrained to a JSON schema.

A backend turns chat ``messages`` into one reply that should follow ``schema`` (the strict
PlannerReply schema of :func:`covillm.planning.prompt.reply_schema`). How hard the schema is
enforced depends on the backend: OpenAI Structured Outputs and llama.cpp grammars enforce it while
decoding, a plain OpenAI-compatible server may only be asked to follow it. The planner therefore
parses and validates every reply itself; a backend only reports what came back and what it cost.
"""

from __future__ import annotations

import json
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from covillm.planning.planner import PlanningError


class LLMError(PlanningError):
    """The model could not be reached or gave no usable answer (one line, for the operator)."""


class LLMTimeoutError(LLMError):
    """The model did not answer within the configured time."""


class LLMUnavailableError(LLMError):
    """The model cannot be used at all: missing key, missing file, unreachable server."""


@dataclass(frozen=True)
class LLMCall:
    """What one completion returned and cost.

    ``parsed`` is the reply decoded as JSON (``None`` when it is not JSON); it is not validated.
    """

    text: str
    parsed: Any
    latency_s: float
    prompt_tokens: int
    completion_tokens: int
    model: str = ""
    mode: str = ""

    @classmethod
    def from_text(
        cls,
        text: str,
        latency_s: float,
        prompt_tokens: int,
        completion_tokens: int,
        model: str = "",
        mode: str = "",
    ) -> LLMCall:
        return cls(text, parse_json(text), latency_s, prompt_tokens, completion_tokens, model, mode)


def parse_json(text: str) -> Any:
    """Decode ``text`` as one JSON value; tolerate a Markdown code fence; ``None`` if not JSON
    (or nested too deep to decode)."""
    body = text.strip()
    if body.startswith("```"):
        body = body.strip("`")
        body = body.removeprefix("json").strip()
    try:
        return json.loads(body)
    except (ValueError, RecursionError):  # RecursionError: nested deeper than Python recurses
        return None


class LLMBackend(ABC):
    """One chat model behind a schema-constrained completion call."""

    name: str = "llm"
    reads_cues: bool = True
    """Whether the prompt carries the rules parser's confident reading
    (:func:`~covillm.planning.prompt.reading_text`); a model fine-tuned on prompts without it
    sets this to ``False`` and sees the prompts it was trained on."""

    @abstractmethod
    def complete(
        self,
        messages: Sequence[dict[str, str]],
        schema: dict[str, Any],
        allowed_ids: Sequence[int],
    ) -> LLMCall:
        """Answer ``messages`` with one reply following ``schema``.

        ``allowed_ids`` are the detection ids the reply may use (already encoded as an enum in
        ``schema``; backends that build their own constraint use them directly).
        Raises :class:`LLMTimeoutError` past the backend's timeout and :class:`LLMError` when the
        model cannot answer.
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the model or connection (optional)."""
