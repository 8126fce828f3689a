"""Errors raised by the perception subpackage."""

from covillm.errors import CovillmError


class PerceptionError(CovillmError):
    """A depth frame cannot be localized: empty ROI, no valid depth, no surface to fit."""
