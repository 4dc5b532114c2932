"""What commands print: data on stdout (one JSON document, or text lines), messages on stderr."""

from __future__ import annotations

import json
import sys
from typing import Any

import typer

from xjac.commands.outcome import Outcome, printable
from xjac.errors import EXIT_WARNINGS


def say(line: str) -> None:
    """A message for a person: stderr, never stdout (stdout carries data); one line, escaped."""
    print(printable(line), file=sys.stderr)


def emit_json(document: Any) -> None:
    """Exactly one JSON document on stdout."""
    sys.stdout.write(json.dumps(document, indent=2, allow_nan=False) + "\n")


def finish(outcome: Outcome, json_out: bool) -> None:
    """Print an Outcome: its document (--json) or lines on stdout, then its messages on stderr; exit
    3 when it is not acceptable."""
    if json_out and outcome.document is not None:
        emit_json(outcome.document)
    else:
        sys.stdout.write("".join(printable(line) + "\n" for line in outcome.lines))
    for line in outcome.messages:
        say(line)
    if not outcome.acceptable:
        raise typer.Exit(EXIT_WARNINGS)
