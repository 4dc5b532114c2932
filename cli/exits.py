"""Errors as exit codes: XjacError's own, Ctrl-C 130, signals 128 + N, a closed stdout 0, else 1 (a bug)."""

from __future__ import annotations

import os
import sys
import traceback
from collections.abc import Iterator
from contextlib import contextmanager

import typer

from cli.output import say
from xjac.errors import EXIT_BUG, Terminated, XjacError


@contextmanager
def exit_codes() -> Iterator[None]:
    try:
        yield
    except XjacError as error:
        for line in error.lines():
            say(line)
        raise typer.Exit(error.exit_code) from None
    except BrokenPipeError:  # the reader of stdout went away (| head): not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise typer.Exit(0) from None
    except KeyboardInterrupt:
        say("interrupted")
        raise typer.Exit(130) from None
    except Terminated as signal_received:
        say(f"terminated (signal {signal_received.signum}); partial output removed")
        raise typer.Exit(128 + signal_received.signum) from None
    except typer.Exit:
        raise
    except Exception:
        traceback.print_exc()
        say("xjac: internal error (a bug): please report it with the task file")
        raise typer.Exit(EXIT_BUG) from None
