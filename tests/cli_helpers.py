"""Running ``frabs`` in-process for the command-line tests."""

from __future__ import annotations

import json

from frabs.cli import main


def run_cli(capsys, *argv):
    """Run the command in-process; return (exit code, stdout, stderr)."""
    try:
        main([str(a) for a in argv])
        code = 0
    except SystemExit as exc:
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def one_json(text: str) -> dict:
    """The one JSON object a ``--json`` command printed (fails on anything else)."""
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1, f"expected one JSON line, got {text!r}"
    return json.loads(lines[0])
