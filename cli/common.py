"""What every command shares: error-to-exit-code mapping and output helpers."""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from pathlib import Path
from typing import Any

import typer

from xjac.errors import EXIT_BUG, InputError, Terminated, XjacError

EXIT_INTERRUPTED = 130


CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069\u2028\u2029]")


def clean(text: str) -> str:
    """Text safe for a terminal, one line: control and bidi-override characters as \\xNN / \\uNNNN."""

    def escape(match: re.Match[str]) -> str:
        code = ord(match.group())
        return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"

    return CONTROL.sub(escape, text)


def say(line: str) -> None:
    """A message for a person: stderr, never stdout (stdout carries data); one line, escaped."""
    print(clean(line), file=sys.stderr)


def write_lines(lines: list[str]) -> None:
    """Human-readable data on stdout, each line escaped like `say`."""
    sys.stdout.write("".join(clean(line) + "\n" for line in lines))


@contextmanager
def exit_codes() -> Iterator[None]:
    """Map XjacError to its exit code with its lines on stderr; Ctrl-C to 130; bugs show a trace."""
    try:
        yield
    except XjacError as error:
        for line in error.lines():
            say(line)
        raise typer.Exit(error.exit_code) from None
    except BrokenPipeError:  # the reader of stdout went away (| head): not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        raise typer.Exit(0) from None
    except KeyboardInterrupt:
        say("interrupted")
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except Terminated as signal_received:
        say(f"terminated (signal {signal_received.signum}); partial output removed")
        raise typer.Exit(128 + signal_received.signum) from None
    except typer.Exit:
        raise
    except Exception:
        import traceback

        traceback.print_exc()
        say("xjac: internal error (a bug): please report it with the task file")
        raise typer.Exit(EXIT_BUG) from None


def progress(text: str) -> AbstractContextManager[Any]:
    """A rich spinner on stderr while `text` is going on, only when stderr is a terminal."""
    if not sys.stderr.isatty():
        return nullcontext()
    from rich.console import Console

    return Console(stderr=True).status(text)


def emit_json(document: Any) -> None:
    """Exactly one JSON document on stdout."""
    sys.stdout.write(json.dumps(document, indent=2, allow_nan=False) + "\n")


def require_extra(module: str, extra: str) -> None:
    """Exit 2 (usage) before any work when an optional extra is not installed, with the command
    that installs it: from a checkout, `pip install -e '.[extra]'`; else `pip install 'xjac[extra]'`."""
    import importlib
    from pathlib import Path

    try:
        importlib.import_module(module)
        return
    except ImportError:
        pass
    checkout = Path(__file__).resolve().parent.parent
    if (checkout / "pyproject.toml").is_file():
        hint = f"pip install -e '{checkout}[{extra}]'"
    else:
        hint = f"pip install 'xjac[{extra}]'"
    say(f"xjac: this option needs the {extra!r} extra, which is not installed: {hint}")
    raise typer.Exit(2)


def option_error(option: str, problem: str) -> InputError:
    """The one line for a bad command-line value: `(command line):1:1: --option: problem` (exit 4)."""
    return InputError([f"(command line):1:1: {option}: {problem}"])


class ProgressBar:
    """A rich progress bar on stderr, only when stderr is a terminal; `with ProgressBar("frames") as
    advance:` yields the callback `advance(done, total)`."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.progress: Any = None

    def __enter__(self) -> Any:
        if sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import Progress

            self.progress = Progress(console=Console(stderr=True), transient=True)
            self.progress.start()
            self.task = self.progress.add_task(self.label, total=None)
        return self.advance

    def advance(self, done: int, total: int) -> None:
        if self.progress is not None:
            self.progress.update(self.task, completed=done, total=total)

    def __exit__(self, *exc: object) -> None:
        if self.progress is not None:
            self.progress.stop()


def task_for_plot(task: Path, plot: Path | None) -> Any:
    """The task's Problem, after checking that the --plot output (if any) can be written: the shared
    start of the commands that read a task and may draw it (call inside exit_codes())."""
    from xjac.atomic import check_output
    from xjac.task.entry import load_task

    if plot is not None:
        check_output(plot, (task,))
    return load_task(task).problem
