"""OpenAI chat models, and any OpenAI-compatible server, through the official ``openai`` client.

On api.openai.com the reply is enforced with Structured Outputs: ``response_format`` of type
``json_schema`` with ``strict: true`` and the schema of :func:`covillm.planning.prompt.reply_schema`
(detection ids and component names as enums). The model is configurable: ``gpt-4.1-mini``
(default), ``gpt-4.1`` or a fine-tuned ``ft:...`` id.

With ``base_url`` the same class talks to a local server (Ollama, vLLM, LM Studio, llama.cpp's
server, ``python -m llama_cpp.server``). Not all of them accept ``json_schema``; in ``mode="auto"``
a server that rejects the request (HTTP 400/422, or any error that names ``response_format``:
llama-cpp-python 0.3 answers ``json_schema`` with a 500 validation error) is asked again, once per
step down this ladder, and the first mode it accepts is kept for the next calls:

1. ``json_schema`` - OpenAI Structured Outputs (OpenAI, vLLM, LM Studio, Ollama, llama.cpp server);
2. ``json_object`` with the schema under ``response_format.schema`` - JSON mode; llama-cpp-python's
   server compiles that schema to a grammar, other servers at least force JSON;
3. ``prompt`` - no ``response_format``; the schema is only written into the system message.

In modes 2 and 3 the schema is also appended to the system message. Whatever the mode, the planner
parses and validates every reply, so a server that ignores the format only costs a retry.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from typing import Any, Literal

from covillm.planning.llm.base import (
    LLMBackend,
    LLMCall,
    LLMError,
    LLMTimeoutError,
    LLMUnavailableError,
)

Mode = Literal["json_schema", "json_object", "prompt"]
MODES: tuple[Mode, ...] = ("json_schema", "json_object", "prompt")
SCHEMA_NAME = "planner_reply"


def response_format(mode: Mode, schema: dict[str, Any]) -> dict[str, Any] | None:
    """The ``response_format`` request field for ``mode`` (``None``: leave it out)."""
    if mode == "json_schema":
        return {
            "type": "json_schema",
            "json_schema": {"name": SCHEMA_NAME, "strict": True, "schema": schema},
        }
    if mode == "json_object":
        return {"type": "json_object", "schema": schema}
    return None


def schema_instruction(schema: dict[str, Any]) -> str:
    """The text that asks for the schema when the server cannot enforce it."""
    return (
        "Answer with one JSON object and nothing else (no prose, no code fence). It must follow "
        f"this JSON schema exactly:\n{json.dumps(schema, separators=(',', ':'))}"
    )


def build_request(
    model: str,
    messages: Sequence[dict[str, str]],
    schema: dict[str, Any],
    mode: Mode = "json_schema",
    max_tokens: int | None = 512,
    temperature: float = 0.0,
) -> dict[str, Any]:
    """Keyword arguments for ``client.chat.completions.create`` (a pure function, no network)."""
    msgs = [dict(m) for m in messages]
    if mode != "json_schema":
        note = schema_instruction(schema)
        if msgs and msgs[0].get("role") == "system":
            msgs[0]["content"] = f"{msgs[0]['content']}\n\n{note}"
        else:
            msgs.insert(0, {"role": "system", "content": note})
    kwargs: dict[str, Any] = {"model": model, "messages": msgs, "temperature": temperature}
    if max_tokens is not None:
        kwargs["max_tokens"] = max_tokens
    rf = response_format(mode, schema)
    if rf is not None:
        kwargs["response_format"] = rf
    return kwargs


def _short(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= 200 else text[:197] + "..."


def _format_rejected(exc: Any) -> bool:
    """A 400/422, or any error naming ``response_format`` (llama-cpp-python answers 500)."""
    return exc.status_code in (400, 422) or "response_format" in str(exc)


class OpenAIBackend(LLMBackend):
    """A chat model behind the OpenAI API or an OpenAI-compatible ``base_url``."""

    name = "openai"

    def __init__(
        self,
        model: str = "gpt-4.1-mini",
        base_url: str | None = None,
        api_key: str | None = None,
        timeout_s: float = 30.0,
        mode: Mode | Literal["auto"] = "auto",
        max_tokens: int | None = 512,
        client: Any = None,
    ) -> None:
        """``api_key`` defaults to ``$OPENAI_API_KEY``; a ``base_url`` server needs none."""
        self.model = model
        self.base_url = base_url
        self.timeout_s = timeout_s
        self.max_tokens = max_tokens
        self.fixed_mode = mode != "auto"
        self.mode: Mode = "json_schema" if mode == "auto" else mode
        self.where = base_url or "the OpenAI API"
        if client is None:
            key = api_key or os.environ.get("OPENAI_API_KEY")
            if not key:
                if base_url is None:
                    raise LLMUnavailableError(
                        "the openai planner needs an API key: set OPENAI_API_KEY, or set "
                        "planner.base_url to an OpenAI-compatible server"
                    )
                key = "not-needed"  # local servers ignore it; the client insists on one
            import openai

            client = openai.OpenAI(
                api_key=key, base_url=base_url, timeout=timeout_s, max_retries=0
            )
        self.client = client

    def _modes(self) -> list[Mode]:
        if self.fixed_mode:
            return [self.mode]
        return list(MODES[MODES.index(self.mode):])

    def complete(
        self,
        messages: Sequence[dict[str, str]],
        schema: dict[str, Any],
        allowed_ids: Sequence[int],
    ) -> LLMCall:
        import openai

        modes = self._modes()
        for i, mode in enumerate(modes):
            request = build_request(self.model, messages, schema, mode, self.max_tokens)
            t0 = time.perf_counter()
            try:
                resp = self.client.chat.completions.create(**request)
            except openai.APITimeoutError as exc:
                raise LLMTimeoutError(
                    f"{self.model} at {self.where} did not answer within {self.timeout_s:g} s"
                ) from exc
            except openai.AuthenticationError as exc:
                raise LLMUnavailableError(
                    f"{self.where} refused the API key: {_short(exc)}"
                ) from exc
            except openai.APIConnectionError as exc:
                raise LLMUnavailableError(f"cannot reach {self.where}: {_short(exc)}") from exc
            except openai.APIStatusError as exc:
                # A compatible server that does not know this response_format: step down.
                if self.base_url is not None and i + 1 < len(modes) and _format_rejected(exc):
                    self.mode = modes[i + 1]
                    continue
                raise LLMError(
                    f"{self.where} rejected the {mode} request for {self.model}: {_short(exc)}"
                ) from exc
            latency = time.perf_counter() - t0
            choice = resp.choices[0] if resp.choices else None
            text = ""
            if choice is not None:
                text = choice.message.content or getattr(choice.message, "refusal", None) or ""
            usage = resp.usage
            return LLMCall.from_text(
                text,
                latency_s=latency,
                prompt_tokens=int(getattr(usage, "prompt_tokens", 0) or 0),
                completion_tokens=int(getattr(usage, "completion_tokens", 0) or 0),
                model=str(getattr(resp, "model", "") or self.model),
                mode=mode,
            )
        raise LLMError(f"{self.where} accepted no response format")  # pragma: no cover

    def close(self) -> None:
        close = getattr(self.client, "close", None)
        if callable(close):
            close()
