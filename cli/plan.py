"""`xjac plan TASK.yaml [-o OUT.mcap] [--json]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, progress, say
from xjac.errors import EXIT_WARNINGS, InputError, PlanningError


def plan(
    task: Annotated[Path, typer.Argument(help="Task file (YAML).", show_default=False)],
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", help="MCAP log to write [default: TASK stem + .mcap here]."),
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print the report as one JSON document.")] = False,
    method: Annotated[
        str | None,
        typer.Option("--method", help="Override redundancy.method (e.g. pseudoinverse, to compare)."),
    ] = None,
    ros2: Annotated[
        bool, typer.Option("--ros2", help="Also write OUT.ros2.mcap: sensor_msgs/msg/JointState in CDR.")
    ] = False,
) -> None:
    """Resolve the redundancy along the task's path; write the joint trajectory to an MCAP log.

    Exit codes: 0 completed, 3 stopped at a singularity (the log up to the hit is written),
    4 invalid task, 1 bug.
    """
    with exit_codes():
        from xjac.planner import plan as run_plan
        from xjac.recording.writer import write_run
        from xjac.report import plan_report, summary_lines
        from xjac.task.build import load_task, resolved
        from xjac.task.load import locate

        spec, problem, text = load_task(task)
        if method is not None:
            from dataclasses import replace

            from xjac.problem import METHODS

            if method not in METHODS:
                raise InputError([f"(command line):1:1: --method: {method!r} is not one of {', '.join(METHODS)}"])
            problem = replace(problem, method=method)  # type: ignore[arg-type]  # checked above
        target = output if output is not None else Path(task.stem + ".mcap")
        if not target.parent.is_dir():
            raise InputError([f"{target}: output folder does not exist"])
        try:
            with progress(f"planning {problem.name}"):
                run = run_plan(problem)
        except PlanningError as error:
            raise InputError([f"{locate(task, error.field)}: {error}"]) from None
        settings = spec.settings.model_dump(mode="json")
        with progress(f"writing {target}"):
            write_run(run, target, text, resolved(spec, problem.name), settings, problem)
        if ros2:
            from xjac.recording.ros2 import ros2_path, write_ros2

            write_ros2(run, ros2_path(target))
            say(f"  ROS 2 log written to {ros2_path(target)}")
        report = plan_report(run, str(task), str(target), problem)
        for line in summary_lines(report):
            say(line)
        if json_out:
            emit_json(report)
    if not run.acceptable:
        raise typer.Exit(EXIT_WARNINGS)
