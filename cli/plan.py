"""`xjac plan TASK.yaml [-o OUT.mcap | --no-log] [--json] [--ros2] [--method M] [--max-samples N]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.exits import exit_codes
from cli.options import Json, Task
from cli.output import finish
from cli.progress import progress

Opt = typer.Option


def plan(
    task: Task,
    output: Annotated[Path | None, Opt("-o", "--output", help="MCAP log (default: TASK's stem + .mcap, here).")] = None,
    no_log: Annotated[bool, Opt("--no-log", metavar="", help="Plan and report only (not with -o or --ros2).")] = False,
    json_out: Json = False,
    method: Annotated[str | None, Opt("--method", help="Override redundancy.method (e.g. pseudoinverse).")] = None,
    ros2: Annotated[bool, Opt("--ros2", metavar="", help="Also write OUT.ros2.mcap (ROS 2 CDR, URDF names).")] = False,
    stamp: Annotated[str, Opt("--stamp", help="The bag's stamps: zero, now, or an ISO 8601 time.")] = "zero",
    max_samples: Annotated[
        int, Opt("--max-samples", min=1, help="Refuse more output samples (memory bound).")
    ] = 2_000_000,
) -> None:
    """Resolve the redundancy along the task's path; write the joint trajectory to an MCAP log.

    Exit codes: 0 completed and every requirement of the task holds; 3 a trajectory was written but
    it stopped or has violations (listed); 4 invalid task or output path; 2 usage; 1 bug; 130 Ctrl-C, 143 SIGTERM.
    """
    with exit_codes():
        from xjac.commands.plan import PlanRequest, plan_task

        request = PlanRequest(task, output, no_log, method, ros2, stamp, max_samples)
        finish(plan_task(request, progress), json_out)
