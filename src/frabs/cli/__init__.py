"""The ``frabs`` command line. Each command lives in its own module."""

from frabs.cli._app import app, main
from frabs.cli import inspect_cmd  # noqa: F401  (registers commands)

__all__ = ["app", "main"]
