"""Crash-safe output: write to a private temporary file beside NAME, rename onto NAME when complete.

The temporary file is created exclusively (tempfile.mkstemp: O_CREAT | O_EXCL, a fresh random
name, never through a link), so a planted symlink, a stale partial file or a second run writing the
same output cannot redirect or damage the write; of two runs, the last complete rename wins, whole.
On any failure (an exception, Ctrl-C, SIGTERM, SIGHUP, a full disk) the temporary file is removed
and an existing NAME is left untouched. NAME itself must be a regular file or absent; a character
device (/dev/null) is written directly, since it cannot be replaced; anything else is refused.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

from xjac.errors import OutputError


def check_output(output: Path, inputs: tuple[Path, ...] = ()) -> None:
    """Refuse an output path that cannot be written safely, before any work is done."""
    text = str(output)
    if text in ("", ".") or text.endswith(os.sep):
        raise OutputError(f"{text or repr(text)}: not a file name (expected a file to write)")
    try:
        info = os.stat(output)
    except FileNotFoundError:
        info = None
    except OSError as error:
        raise OutputError(f"{output}: cannot be written ({error.strerror})") from None
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise OutputError(f"{output}: is a folder (expected a file to write)")
        if not (stat.S_ISREG(info.st_mode) or stat.S_ISCHR(info.st_mode)):
            raise OutputError(f"{output}: is not a regular file (a FIFO, socket or block device is never replaced)")
        for source in inputs:
            try:
                same = os.path.samefile(source, output)
            except OSError:
                same = False
            if same:
                raise OutputError(f"{output}: is the input file {source} (it would be replaced; choose another output)")
        if stat.S_ISCHR(info.st_mode):
            return
    folder = output.parent
    if not folder.is_dir():
        raise OutputError(f"{output}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{output}: the folder {folder} is not writable")


def _is_device(output: Path) -> bool:
    try:
        return stat.S_ISCHR(os.stat(output).st_mode)
    except OSError:
        return False


@contextmanager
def atomic_output(output: Path) -> Iterator[BinaryIO]:
    """Yield a binary stream; on success its content replaces `output`, on failure it is removed."""
    check_output(output)
    if _is_device(output):
        with _writing(output), open(output, "wb") as device:
            yield device
        return
    descriptor, name = tempfile.mkstemp(prefix=f".{output.name}.", suffix=".partial", dir=output.parent)
    partial = Path(name)
    try:
        with _writing(output), os.fdopen(descriptor, "wb") as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(partial, 0o666 & ~_umask())
        check_output(output)  # it may have become something else meanwhile
        os.replace(partial, output)
    finally:
        partial.unlink(missing_ok=True)


@contextmanager
def _writing(output: Path) -> Iterator[None]:
    """OSError while writing (full disk, file too large, I/O error) -> one line, exit 4."""
    try:
        yield
    except OSError as error:
        raise OutputError(f"{output}: cannot be written ({error.strerror or error}); nothing was left behind") from None


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current
