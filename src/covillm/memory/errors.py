"""Errors raised by the memory of components."""

from covillm.errors import CovillmError


class ComponentMemoryError(CovillmError):
    """The memory store cannot be read, written or exported."""
