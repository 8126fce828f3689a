"""Exception hierarchy shared by every subpackage.

Each subpackage raises its own subclass so that callers (and the CLI) can tell a bad input file
from a camera fault or a robot fault, and report it in one line without a traceback.
"""


class CovillmError(Exception):
    """Base class for every error this package raises on purpose."""


class ConfigError(CovillmError):
    """A configuration file or value is invalid."""


class InputError(CovillmError):
    """A user-supplied file or argument is missing, malformed or inconsistent."""
