"""Errors raised by the memory of components."""

from covillm.errors import CovillmError


class MemoryError_(CovillmError):  # noqa: N801  (the builtin MemoryError means out of memory)
    """The memory store cannot be read, written or exported."""
