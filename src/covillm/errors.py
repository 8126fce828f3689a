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


def describe_validation(exc: Exception, default: str = "value") -> str:
    """``"field.path: message (allowed: ge 0.0, le 1.0)"`` for the first error of a pydantic
    ``ValidationError``: the one line a user needs to fix a file."""
    errors = getattr(exc, "errors", None)
    if errors is None:
        return str(exc)
    first = errors()[0]
    where = ".".join(str(p) for p in first["loc"]) or default
    ctx = first.get("ctx") or {}
    bounds = [f"{k} {v}" for k, v in ctx.items() if k in ("ge", "gt", "le", "lt")]
    msg = str(first["msg"])
    if bounds:
        msg += f" (allowed: {', '.join(bounds)})"
    return f"{where}: {msg}"
