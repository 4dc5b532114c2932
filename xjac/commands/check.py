"""`xjac check` (a task validated and resolved, without planning) and `xjac schema`."""

from __future__ import annotations

import json
from pathlib import Path

from xjac.commands.outcome import Outcome
from xjac.errors import PlanningError
from xjac.problem import Problem
from xjac.reporting.report import tip_at, tip_line
from xjac.resolve.branch.start import solve_start
from xjac.task.entry import load_task
from xjac.task.spec import task_schema


def check_task(task: Path) -> Outcome:
    """The resolved task (every default filled in): JSON, or YAML lines; a one-line summary."""
    loaded = load_task(task)
    problem = loaded.problem
    summary = (
        f"{task}: ok ({problem.chain.n} joints, {len(problem.path.segments)} segments, "
        f"{problem.path.duration:g} s, method {problem.method}, active {problem.active})"
    )
    return Outcome(loaded.resolved(), tuple(loaded.resolved_yaml().splitlines()), (summary, _start_line(problem)))


def _start_line(problem: Problem) -> str:
    """Where the tool is at the start: at initial.joints as given, or at the start `auto` finds."""
    try:
        theta, _ = solve_start(problem)
    except PlanningError as error:
        return f"  start: not found ({error}); plan says the same"
    how = "initial.joints" if problem.initial.joints is not None else "the start found"
    return f"  tip at {how} {[round(float(v), 6) for v in theta]}: {tip_line(tip_at(problem.chain, theta))}"


def schema_text() -> Outcome:
    """The JSON Schema of the task file format (for editors), as text lines."""
    return Outcome(None, tuple(json.dumps(task_schema(), indent=2).splitlines()))
