"""The atlas's time bound: a deadline its long loops check between batches, and their progress.

`with spending(seconds, advance):` around the work sets the budget; `spend(done, total, stage)`
in each loop reports progress and raises OverBudget once the deadline has passed, so no atlas runs
longer than its limit plus one batch. Outside `spending` there is no limit (the library's default).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

from xjac.errors import XjacError


class OverBudget(XjacError):
    """The work ran past its time limit (the CLI's --max-seconds); nothing was written."""

    def __init__(self, seconds: float, stage: str) -> None:
        super().__init__(
            f"(command line):1:1: --max-seconds: the atlas ran past its limit of {seconds:g} s ({stage}); "
            "lower --grid or raise --max-seconds"
        )


@dataclass
class _Budget:
    seconds: float  # the limit as the user gave it (the message's)
    deadline: float
    advance: Callable[[int, int], None]


_CURRENT: ContextVar[_Budget | None] = ContextVar("atlas_budget", default=None)


@contextmanager
def spending(limit: float, started: float, advance: Callable[[int, int], None]) -> Iterator[None]:
    """A deadline `limit` seconds after `started` (time.monotonic()) for the work inside, with
    `advance(done, total)` for progress."""
    token = _CURRENT.set(_Budget(limit, started + limit, advance))
    try:
        yield
    finally:
        _CURRENT.reset(token)


def spend(done: int, total: int, stage: str) -> None:
    """Progress of a loop; raises OverBudget past the deadline."""
    budget = _CURRENT.get()
    if budget is None:
        return
    budget.advance(done, total)
    if time.monotonic() > budget.deadline:
        raise OverBudget(budget.seconds, stage)


def remaining() -> float:
    """Seconds left (infinity outside `spending`)."""
    budget = _CURRENT.get()
    return float("inf") if budget is None else budget.deadline - time.monotonic()
