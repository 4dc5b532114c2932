"""How the process meets signals: SIGTERM and SIGHUP (timeout, CI, docker stop, a closed terminal)
unwind like Ctrl-C, so partial files are removed; SIGXFSZ is ignored, so a file-size limit is an
OSError (one line, exit 4)."""

from __future__ import annotations

import signal

from xjac.errors import Terminated


def _terminate(signum: int, frame: object) -> None:
    raise Terminated(signum)


def install() -> None:
    """The handlers above, for this process."""
    for name in ("SIGTERM", "SIGHUP"):
        signal.signal(getattr(signal, name), _terminate)
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
