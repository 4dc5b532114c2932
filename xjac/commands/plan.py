"""`xjac plan`: load a task, check its size and outputs before any work, plan, write the log (and
the ROS 2 bag), and report."""

from __future__ import annotations

import datetime
import fcntl
import os
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

from xjac.atomic import check_output
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Outcome, Progress, quiet
from xjac.errors import InputError, PlanningError, UsageError, option_error
from xjac.numerics.compiled import NEEDS_NUMBA
from xjac.numerics.kernel import available
from xjac.problem import MAX_SAMPLES, METHODS, Problem, too_many_samples
from xjac.recording.ros2 import ros2_path, write_ros2
from xjac.recording.writer import write_run
from xjac.reporting.report import plan_report, summary_lines
from xjac.resolve.branch.backends import compiling
from xjac.resolve.planner import plan
from xjac.run import Run
from xjac.task.entry import LoadedTask, load_task

DEFAULT_MAX_SAMPLES = MAX_SAMPLES


@dataclass(frozen=True)
class PlanRequest:
    """What `xjac plan` was asked: the task, where the log goes (None: TASK's stem + .mcap here),
    no log at all, a method overriding the task's, a ROS 2 bag beside it with its stamps, and the
    largest sample count accepted (memory bound)."""

    task: Path
    output: Path | None = None
    no_log: bool = False
    method: str | None = None
    ros2: bool = False
    stamp: str = "zero"
    max_samples: int = DEFAULT_MAX_SAMPLES


def stamp_ns(text: str) -> int:
    """--stamp as nanoseconds since the epoch: zero, now, or an ISO 8601 time (UTC when unzoned)."""
    if text == "zero":
        return 0
    if text == "now":
        return time.time_ns()
    try:
        moment = datetime.datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError:
        raise UsageError(f"(command line):1:1: --stamp: {text!r}: expected zero, now, or an ISO 8601 time") from None
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=datetime.timezone.utc)
    seconds = moment.timestamp()
    if not 0 <= seconds < 2**31:
        raise UsageError(f"(command line):1:1: --stamp: {text!r}: must lie between 1970 and 2038 (ROS 2 stamps)")
    return int(round(seconds * 1e9))


def _checked(request: PlanRequest, loaded: LoadedTask) -> tuple[Problem, Path | None]:
    """The problem to plan (with --method) and the log's path, every bound checked before work."""
    problem = loaded.problem
    if problem.timing is not None and problem.timing.mode == "retime":
        require_extra("toppra", "timing")
    if problem.settings.kernel == "compiled" and not available():  # refused where the file asks for it
        raise InputError([f"{loaded.locate(('settings', 'kernel'))}: {NEEDS_NUMBA}"])
    if request.method is not None:
        if request.method not in METHODS:
            raise option_error("--method", f"{request.method!r} is not one of {', '.join(METHODS)}")
        problem = replace(problem, method=request.method)  # type: ignore[arg-type]  # checked above
    too_many = too_many_samples(problem, request.max_samples)
    if too_many is not None:
        raise InputError([f"{loaded.locate(('settings', 'rate'))}: {too_many}, or raise --max-samples"])
    if request.ros2 and not request.no_log:  # the bag's last stamp must fit ROS 2's 32-bit seconds
        last = stamp_ns(request.stamp) / 1e9 + problem.path.duration
        if last >= 2**31:
            raise UsageError(
                f"(command line):1:1: --stamp: {request.stamp!r} plus the run's {problem.path.duration:g} s "
                "passes 2038-01-19T03:14:07Z, the last ROS 2 stamp (32-bit seconds)"
            )
    target = None if request.no_log else request.output or Path(request.task.stem + ".mcap")
    for path in [] if target is None else [target, ros2_path(target)] if request.ros2 else [target]:
        check_output(path, loaded.inputs)
    return problem, target


def _write_logs(
    request: PlanRequest, loaded: LoadedTask, problem: Problem, run: Run, target: Path, offset: int
) -> None:
    """The log, and with --ros2 the bag beside it, committed together: the bag is written aside
    first, the log takes its place, then the bag takes its own; a failure on the way leaves both
    paths as they were (an existing file is never replaced by half of a pair)."""
    if not request.ros2:
        write_run(run, target, loaded.text, loaded.resolved(), loaded.settings, problem, loaded.urdf)
        return
    if offset / 1e9 + float(run.t[-1]) >= 2**31:  # checked before planning with the planned duration
        raise UsageError(
            f"(command line):1:1: --stamp: {request.stamp!r} plus the retimed run's {float(run.t[-1]):g} s "
            "passes 2038-01-19T03:14:07Z, the last ROS 2 stamp (32-bit seconds); nothing was written"
        )
    bag = ros2_path(target)
    descriptor, name = tempfile.mkstemp(prefix=f".{bag.name}.", suffix=".staged", dir=bag.parent)
    os.close(descriptor)  # a fresh name of this run's own: two runs on one -o never share a staged bag
    staged = Path(name)
    try:
        write_ros2(run, problem, staged, offset, loaded.urdf, loaded.text)
        with _folder_locked(target.parent):  # the pair is committed whole: no run's bag beside another's log
            write_run(run, target, loaded.text, loaded.resolved(), loaded.settings, problem, loaded.urdf)
            os.replace(staged, bag)
    finally:
        staged.unlink(missing_ok=True)


@contextmanager
def _folder_locked(folder: Path) -> Iterator[None]:
    """An exclusive advisory lock on the folder itself (no lock file is left behind)."""
    descriptor = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX)
        yield
    finally:
        os.close(descriptor)  # closing releases the lock


def plan_task(request: PlanRequest, progress: Progress = quiet) -> Outcome:
    """Plan the task and write its log; the Outcome's document is the PlanReport (--json)."""
    if request.no_log and (request.output is not None or request.ros2):
        raise UsageError("(command line):1:1: --no-log: a log is not written with --no-log: drop -o/--ros2 or --no-log")
    if request.ros2:
        require_extra("rosbags", "ros2")
    offset = stamp_ns(request.stamp)
    loaded = load_task(request.task)
    problem, target = _checked(request, loaded)
    try:
        cold = " (compiling the kernel first: a minute or two, once)" if compiling(problem) else ""
        with progress(f"planning {problem.name}{cold}"):
            run = plan(problem)
    except PlanningError as error:
        raise InputError([f"{loaded.locate(error.field)}: {error}"]) from None
    messages: list[str] = []
    if target is not None:
        with progress(f"writing {target}"):
            _write_logs(request, loaded, problem, run, target, offset)
        if request.ros2:
            messages.append(f"  ROS 2 log written to {ros2_path(target)}")
    report = plan_report(run, str(request.task), None if target is None else str(target), problem).as_dict()
    if request.ros2 and target is not None:
        report["ros2_output"] = str(ros2_path(target))  # beside `output`: where the bag went
    return Outcome(report, (), (*messages, *summary_lines(report)), run.acceptable)
