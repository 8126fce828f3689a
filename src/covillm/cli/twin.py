"""covillm twin: commands registered on the shared app."""

from covillm.cli.app import app  # noqa: F401
