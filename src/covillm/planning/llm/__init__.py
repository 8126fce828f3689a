"""LLM backends: OpenAI (and any OpenAI-compatible server) and an embedded GGUF model."""

from covillm.planning.llm.base import (
    LLMBackend,
    LLMCall,
    LLMError,
    LLMTimeoutError,
    LLMUnavailableError,
)

__all__ = ["LLMBackend", "LLMCall", "LLMError", "LLMTimeoutError", "LLMUnavailableError"]
