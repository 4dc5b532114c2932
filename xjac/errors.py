"""Errors a user can cause. Each one says what is wrong, where, and what was expected.

Exit codes (one mapping, used by the CLI): 0 ok, 1 bug, 2 usage, 3 finished with warnings,
4 invalid input.
"""

from __future__ import annotations

EXIT_BUG = 1
EXIT_USAGE = 2
EXIT_WARNINGS = 3
EXIT_INVALID = 4

#: |number| the numerics can carry in any input (lengths, coordinates, times, rates).
MAX_MAGNITUDE = 1e12


class XjacError(Exception):
    """Base of every error a user can cause; `exit_code` is what the CLI returns."""

    exit_code = EXIT_INVALID

    def lines(self) -> list[str]:
        """The message as one or more complete lines."""
        return [str(self)]


class InputError(XjacError):
    """A task or obstacle file that cannot be used; carries one line per problem."""

    def __init__(self, problems: list[str]) -> None:
        super().__init__("\n".join(problems))
        self.problems = problems

    def lines(self) -> list[str]:
        return list(self.problems)


class ModelError(XjacError):
    """A problem object built with arguments that make no sense (wrong shapes, bad values)."""


class PlanningError(XjacError):
    """A valid task that cannot be planned: the start cannot be reached, the path leaves reach.

    `field` is the task-file field at fault (e.g. ("initial", "joints")), so the CLI can point
    at its line and column.
    """

    def __init__(self, message: str, field: tuple[str | int, ...] = ()) -> None:
        super().__init__(message)
        self.field = field


class LogError(XjacError):
    """A log file that cannot be read at all."""


class OutputError(XjacError):
    """An output path that cannot be written safely (a folder, the input file, a full disk)."""


class UsageError(XjacError):
    """A command-line value the command cannot take (exit 2, as typer's own usage errors)."""

    exit_code = EXIT_USAGE


def option_error(option: str, problem: str) -> InputError:
    """The one line for a bad command-line value: `(command line):1:1: --option: problem` (exit 4)."""
    return InputError([f"(command line):1:1: {option}: {problem}"])


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived: unwind like Ctrl-C (partial files removed), exit 128 + signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum
