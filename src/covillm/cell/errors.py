"""Errors of the cell package (the loop and its records)."""

from __future__ import annotations

from covillm.errors import CovillmError


class RunFailedError(CovillmError):
    """A run ended on an unexpected exception; the arm was stopped and the traceback is kept in
    the run's ``run.json``."""
