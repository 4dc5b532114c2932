"""xjac: redundancy resolution for redundant arms (planar chains and URDF arms) by the extended
Jacobian (Baillieul).

The public API (each part is imported on first use, so `import xjac` and `xjac --help` stay fast):

    from xjac import load_task, plan
    problem = load_task("tasks/ex3_1_manipulability.yaml")
    run = plan(problem)
    print(run.status, run.acceptable, [hit.message for hit in run.singularities])
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from xjac.version import __version__

if TYPE_CHECKING:
    from xjac.events import Event, SingularityHit, Violation
    from xjac.problem import Problem
    from xjac.reporting.analysis import Analysis
    from xjac.resolve.planner import plan
    from xjac.run import Run

__all__ = [
    "Analysis",
    "Event",
    "Problem",
    "Run",
    "SingularityHit",
    "Violation",
    "__version__",
    "analyze",
    "load_task",
    "plan",
]

_HOMES = {
    "plan": "xjac.resolve.planner",
    "Problem": "xjac.problem",
    "Run": "xjac.run",
    "Event": "xjac.events",
    "SingularityHit": "xjac.events",
    "Violation": "xjac.events",
    "Analysis": "xjac.reporting.analysis",
}


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'xjac' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def load_task(path: str | Path) -> Problem:
    """The planning problem of a task file, validated (xjac.errors.InputError says where it is wrong)."""
    from xjac.task.entry import load_task as load

    return load(Path(path)).problem


def analyze(path: str | Path) -> Analysis:
    """The report of an MCAP log written by xjac, from the log alone."""
    from xjac.recording.reader import read_log
    from xjac.recording.recorded import TOPICS
    from xjac.reporting.analysis import analyze as report

    return report(read_log(Path(path), TOPICS))
