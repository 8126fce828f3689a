"""``covillm`` command line: thin commands, each delegating to one function of the package.

Errors the package raises on purpose (:class:`~covillm.errors.CovillmError`) print one line to
stderr and exit 2; nothing prints a traceback.
"""

from __future__ import annotations

import sys

import typer

from covillm.cli import bench as _bench  # noqa: F401  (registers commands)
from covillm.cli import calibrate as _calibrate  # noqa: F401
from covillm.cli import check as _check  # noqa: F401
from covillm.cli import console as _console  # noqa: F401
from covillm.cli import demo as _demo  # noqa: F401
from covillm.cli import finetune as _finetune  # noqa: F401
from covillm.cli import localize as _localize  # noqa: F401
from covillm.cli import memory as _memory  # noqa: F401
from covillm.cli import plan as _plan  # noqa: F401
from covillm.cli import run as _run  # noqa: F401
from covillm.cli import runs as _runs  # noqa: F401
from covillm.cli import twin as _twin  # noqa: F401
from covillm.cli.app import app
from covillm.errors import CovillmError

# typer bundles its own click; its usage errors (bad option values, unknown commands) share the
# base class of the public ``typer.BadParameter``.
_USAGE_ERROR: type[Exception] = typer.BadParameter.__mro__[1]


def main() -> None:
    try:
        code = app(standalone_mode=False)
    except _USAGE_ERROR as exc:
        ctx = getattr(exc, "ctx", None)
        hint = f" (see: {ctx.command_path} --help)" if ctx is not None else ""
        message = exc.format_message()  # type: ignore[attr-defined]
        print(f"covillm: error: {message}{hint}", file=sys.stderr)
        sys.exit(2)
    except typer.Abort:
        print("covillm: interrupted", file=sys.stderr)
        sys.exit(130)
    except CovillmError as exc:
        print(f"covillm: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("covillm: interrupted", file=sys.stderr)
        sys.exit(130)
    sys.exit(code if isinstance(code, int) else 0)


__all__ = ["app", "main"]
