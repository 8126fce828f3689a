"""Typed errors of the calibration package: each says, in one line, what to do differently."""

from __future__ import annotations

from covillm.errors import CovillmError


class CalibrationError(CovillmError):
    """A calibration could not be computed from the data it was given."""


class TooFewPosesError(CalibrationError):
    """Fewer usable poses than the solver needs."""


class TooLittleRotationError(CalibrationError):
    """The poses do not rotate enough (or only about one axis) to pin down the extrinsic."""


class DuplicatePosesError(CalibrationError):
    """Two poses are the same: the pair carries no information and breaks some solvers."""


class BoardNotSeenError(CalibrationError):
    """The ChArUco board (or the task-board marker) was not found in the image."""
