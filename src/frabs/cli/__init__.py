"""The ``frabs`` command line. Each command lives in its own module."""

import frabs.cli.nn_cmds  # noqa: F401  (registers train, evaluate, grid-search)
from frabs.cli import abs_cmds, inspect_cmd, sim_cmds  # noqa: F401  (registers commands)
from frabs.cli._app import app, main

__all__ = ["app", "main"]
