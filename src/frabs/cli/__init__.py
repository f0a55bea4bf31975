"""The ``frabs`` command line. Each command lives in its own module."""

from frabs.cli import inspect_cmd, sim_cmds  # noqa: F401  (registers commands)
from frabs.cli._app import app, main

__all__ = ["app", "main"]
