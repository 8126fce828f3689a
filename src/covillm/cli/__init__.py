"""``covillm`` command line: thin commands, each delegating to one function of the package.

Errors the package raises on purpose (:class:`~covillm.errors.CovillmError`) print one line to
stderr and exit 2; nothing prints a traceback.
"""

from __future__ import annotations

import sys

from covillm.cli import localize as _localize  # noqa: F401  (registers commands)
from covillm.cli.app import app
from covillm.errors import CovillmError


def main() -> None:
    try:
        app()
    except CovillmError as exc:
        print(f"covillm: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("covillm: interrupted", file=sys.stderr)
        sys.exit(130)


__all__ = ["app", "main"]
