"""`xjac plan TASK.yaml [-o OUT.mcap | --no-log] [--json] [--ros2] [--method M] [--max-samples N]`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cli.common import emit_json, exit_codes, option_error, progress, require_extra, say
from xjac.errors import EXIT_WARNINGS, InputError, PlanningError

DEFAULT_MAX_SAMPLES = 2_000_000


def plan(
    task: Annotated[Path, typer.Argument(help="Task file (YAML).", show_default=False)],
    output: Annotated[
        Path | None,
        typer.Option(
            "-o", "--output", help="MCAP log to write (default: the task's stem + .mcap, here).", show_default=False
        ),
    ] = None,
    no_log: Annotated[
        bool, typer.Option("--no-log", metavar="", help="Plan and report only; write no log (not with -o or --ros2).")
    ] = False,
    json_out: Annotated[
        bool, typer.Option("--json", metavar="", help="Print the report as one JSON document.")
    ] = False,
    method: Annotated[
        str | None,
        typer.Option(
            "--method", help="Override redundancy.method (e.g. pseudoinverse, to compare).", show_default=False
        ),
    ] = None,
    ros2: Annotated[
        bool,
        typer.Option(
            "--ros2",
            metavar="",
            help="Also write OUT.ros2.mcap (CDR): /joint_states, /tf, /robot_description (URDF), /joint_trajectory.",
        ),
    ] = False,
    stamp: Annotated[
        str,
        typer.Option("--stamp", help="Stamps of the ROS 2 bag: zero, now, or an ISO 8601 time (2026-01-01T12:00:00Z)."),
    ] = "zero",
    max_samples: Annotated[
        int,
        typer.Option("--max-samples", min=1, help="Refuse tasks with more output samples than this (memory bound)."),
    ] = DEFAULT_MAX_SAMPLES,
) -> None:
    """Resolve the redundancy along the task's path; write the joint trajectory to an MCAP log.

    Exit codes: 0 completed and every requirement of the task holds (tip on its path to tolerance,
    constraints, clearance, joint limits); 3 a trajectory was written but it stopped (singularity,
    collision, joint limit, lost branch) or has violations, all listed; 4 invalid task or output
    path; 2 usage (bad option, missing extra); 1 bug; 130 Ctrl-C; 143 SIGTERM; 129 SIGHUP.
    """
    if no_log and (output is not None or ros2):
        raise typer.BadParameter(
            "a log is not written with --no-log: drop -o/--ros2 or --no-log", param_hint="--no-log"
        )
    if ros2:
        require_extra("mcap_ros2", "ros2")
    offset = _stamp_ns(stamp)
    with exit_codes():
        from xjac.atomic import check_output
        from xjac.recording.writer import write_run
        from xjac.reporting.report import plan_report, summary_lines
        from xjac.resolve.planner import plan as run_plan
        from xjac.task.entry import load_task

        loaded = load_task(task)
        problem = loaded.problem
        if method is not None:
            from dataclasses import replace

            from xjac.problem import METHODS

            if method not in METHODS:
                raise option_error("--method", f"{method!r} is not one of {', '.join(METHODS)}")
            problem = replace(problem, method=method)  # type: ignore[arg-type]  # checked above
        if problem.timing is not None and problem.timing.mode == "retime":
            require_extra("toppra", "timing")  # exit 2 before any work, with the install command
        samples = problem.sample_count
        if samples > max_samples:
            raise InputError(
                [
                    f"{loaded.locate(('settings', 'rate'))}: settings.rate: {samples} samples "
                    f"({problem.path.duration:g} s at {problem.settings.rate:g}/s) is more than --max-samples "
                    f"{max_samples} (about 1 KB of memory each while planning); lower the rate or raise --max-samples"
                ]
            )
        target = None if no_log else output if output is not None else Path(task.stem + ".mcap")
        if target is not None:
            check_output(target, (task,))
        if ros2 and target is not None:
            from xjac.recording.ros2 import ros2_path

            check_output(ros2_path(target), (task,))
        try:
            with progress(f"planning {problem.name}"):
                run = run_plan(problem)
        except PlanningError as error:
            raise InputError([f"{loaded.locate(error.field)}: {error}"]) from None
        if target is not None:
            with progress(f"writing {target}"):
                write_run(run, target, loaded.text, loaded.resolved(), loaded.settings, problem, loaded.urdf)
        if ros2 and target is not None:
            from xjac.recording.ros2 import ros2_path, write_ros2

            write_ros2(run, problem, ros2_path(target), offset)
            say(f"  ROS 2 log written to {ros2_path(target)}")
        report = plan_report(run, str(task), None if target is None else str(target), problem).as_dict()
        for line in summary_lines(report):
            say(line)
        if json_out:
            emit_json(report)
    if not run.acceptable:
        raise typer.Exit(EXIT_WARNINGS)


def _stamp_ns(text: str) -> int:
    """--stamp as nanoseconds since the epoch: zero, now, or an ISO 8601 time (UTC when unzoned)."""
    import datetime
    import time

    if text == "zero":
        return 0
    if text == "now":
        return time.time_ns()
    try:
        moment = datetime.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise typer.BadParameter(f"{text!r}: expected zero, now, or an ISO 8601 time", param_hint="--stamp") from None
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=datetime.timezone.utc)
    seconds = moment.timestamp()
    if not 0 <= seconds < 2**31:
        raise typer.BadParameter(f"{text!r}: must lie between 1970 and 2038 (ROS 2 stamps)", param_hint="--stamp")
    return int(round(seconds * 1e9))
