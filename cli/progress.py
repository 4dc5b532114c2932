"""Progress on stderr, only when stderr is a terminal: a spinner for a step, a bar for counted work."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from typing import Any

from xjac.commands.outcome import Advance, ignore


def progress(text: str) -> AbstractContextManager[Any]:
    """A rich spinner while `text` is going on."""
    if not sys.stderr.isatty():
        return nullcontext()
    from rich.console import Console

    return Console(stderr=True).status(text)


@contextmanager
def progress_bar(label: str) -> Iterator[Advance]:
    """`with progress_bar("frames") as advance:` yields the callback advance(done, total)."""
    if not sys.stderr.isatty():
        yield ignore
        return
    from rich.console import Console
    from rich.progress import Progress

    with Progress(console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(label, total=None)
        yield lambda done, total: bar.update(task, completed=done, total=total)
