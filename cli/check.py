"""`xjac check TASK.yaml` and `xjac schema`."""

from __future__ import annotations

from cli.exits import exit_codes
from cli.options import Json, Task
from cli.output import finish


def check(task: Task, json_out: Json = False) -> None:
    """Validate a task file without planning; print it resolved (every default filled in)."""
    with exit_codes():
        from xjac.commands.check import check_task

        finish(check_task(task), json_out)


def schema() -> None:
    """Print the JSON Schema of the task file format (for editors)."""
    with exit_codes():
        from xjac.commands.check import schema_text

        finish(schema_text(), False)
