"""`xjac check` (a task validated and resolved, without planning) and `xjac schema`."""

from __future__ import annotations

import json
from pathlib import Path

from xjac.commands.outcome import Outcome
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
    return Outcome(loaded.resolved(), tuple(loaded.resolved_yaml().splitlines()), (summary,))


def schema_text() -> Outcome:
    """The JSON Schema of the task file format (for editors), as text lines."""
    return Outcome(None, tuple(json.dumps(task_schema(), indent=2).splitlines()))
