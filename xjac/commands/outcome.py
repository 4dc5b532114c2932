"""The value every command function returns to the CLI."""

from __future__ import annotations

import re
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Outcome:
    """What a command produced: `document` for --json (None: the command has none), `lines` the text
    for stdout otherwise, `messages` for stderr (printed in either case), and `acceptable` False when
    the result must exit 3 (a stop, violations, losses: listed in the document and the messages)."""

    document: Any
    lines: tuple[str, ...] = ()
    messages: tuple[str, ...] = ()
    acceptable: bool = True


#: how a command shows that a long step is going on: progress("planning x") is a context manager
Progress = Callable[[str], AbstractContextManager[Any]]
#: how a command reports how far a counted step is: advance(done, total)
Advance = Callable[[int, int], None]


def quiet(text: str) -> AbstractContextManager[Any]:
    """No progress display (the default outside a terminal)."""
    return nullcontext()


def ignore(done: int, total: int) -> None:
    """No progress bar."""


CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069\u2028\u2029]")


def printable(text: str) -> str:
    """Text safe for a terminal, one line: control and bidi-override characters as \\xNN / \\uNNNN."""

    def escape(match: re.Match[str]) -> str:
        code = ord(match.group())
        return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"

    return CONTROL.sub(escape, text)
