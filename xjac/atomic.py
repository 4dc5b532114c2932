"""Crash-safe output: write to NAME.partial, rename onto NAME only when complete."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_output(output: Path) -> Iterator[Path]:
    """Yield the partial path to write; on success it replaces `output`, on any failure
    (an exception, Ctrl-C) it is removed and an existing `output` is left untouched."""
    partial = output.with_name(output.name + ".partial")
    try:
        yield partial
        os.replace(partial, output)
    finally:
        if partial.exists():
            partial.unlink()
