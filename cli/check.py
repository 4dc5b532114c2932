"""`xjac check TASK.yaml` and `xjac schema`."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, say


def check(
    task: Annotated[Path, typer.Argument(help="Task file (YAML).", show_default=False)],
    json_out: Annotated[bool, typer.Option("--json", metavar="", help="Print the resolved task as JSON.")] = False,
) -> None:
    """Validate a task file without planning; print it resolved (every default filled in)."""
    with exit_codes():
        import yaml

        from xjac.task.entry import load_task

        loaded = load_task(task)
        problem, document = loaded.problem, loaded.resolved()
        if json_out:
            emit_json(document)
        else:
            sys.stdout.write(yaml.safe_dump(document, sort_keys=False))
        say(
            f"{task}: ok ({problem.chain.n} joints, {len(problem.path.segments)} segments, "
            f"{problem.path.duration:g} s, method {problem.method}, active {problem.active})"
        )


def schema() -> None:
    """Print the JSON Schema of the task file format (for editors)."""
    with exit_codes():
        from xjac.task.spec import task_schema

        sys.stdout.write(json.dumps(task_schema(), indent=2) + "\n")
