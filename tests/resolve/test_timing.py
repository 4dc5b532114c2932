"""timing.py: re-timing under joint limits changes only when each configuration is reached."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, UNIT3, run_xjac
from xjac.paths import Hold, Line, PathSegment, TipPath
from xjac.problem import Initial, Problem, Settings, Timing
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.criteria import Sin2
from xjac.resolve.planner import plan
from xjac.resolve.timing import SLACK, accelerations

pytest.importorskip("toppra")

START = np.array([-0.7663012599474617, 1.011279923074326, 1.011279923074326])  # f = (2, 0.5), G = 0


def _problem(end: np.ndarray, duration: float, hold: float, timing: Timing | None) -> Problem:
    x0 = np.array([2.0, 0.5])
    segments = [PathSegment(Line(x0, end), 0.0, duration, "min_jerk")]
    if hold:
        segments.append(PathSegment(Hold(end), duration, hold))
    return Problem(
        name="timed",
        chain=UNIT3,
        path=TipPath(tuple(segments)),
        constraints={"manip": Optimal(Sin2(), "maximize")},
        active="manip",
        initial=Initial(joints=START),
        settings=Settings(rate=200.0),
        timing=timing,
    )


def _uniform_slowdown(planned, velocity: float, acceleration: float) -> float:  # noqa: ANN001
    """The shortest duration of the planned profile slowed down uniformly (t -> k t) within the
    limits, by bisection on k: speeds scale by 1/k, accelerations by 1/k^2."""
    speed = np.max(np.abs(planned.theta_dot))
    accel = np.max(np.abs(accelerations(planned.t, planned.theta_dot)))
    low, high = 1e-3, 1e3
    for _ in range(200):
        k = np.sqrt(low * high)
        if speed / k <= velocity and accel / k**2 <= acceleration:
            high = k
        else:
            low = k
    return high * float(planned.t[-1])


ends = st.tuples(st.floats(0.3, 1.6), st.floats(0.3, 2.0)).map(np.array)


@settings(max_examples=40, deadline=None)
@example(np.array([1.0, 1.0]), 1.9902018510605557, 0.0, 1.0, 4.0)  # found in CI: 24 % slower than a uniform
# slow-down when only the planned time parametrized the path (rest to rest cost a ramp of sd)
@example(np.array([1.0, 1.5]), 3.0, 0.0, 1.0, 12.0)  # found: the fine arc-length grid failed, only capped
# planned-time attempts solved (2.6 times a uniform slow-down); coarser grids are tried now
@example(np.array([1.5, 0.5]), 1.0, 0.0, 1.0, 4.0)  # found: two samples at rest a chord apart got one time
@given(ends, st.floats(0.5, 3.0), st.sampled_from([0.0, 0.3]), st.floats(0.2, 5.0), st.floats(0.5, 20.0))
def test_retiming_keeps_the_path_and_respects_every_limit(end, duration, hold, vmax, amax) -> None:  # noqa: ANN001
    planned = plan(_problem(end, duration, hold, None))
    if not planned.acceptable:
        return  # a path through a singularity: nothing to retime here
    timed = plan(_problem(end, duration, hold, Timing(np.full(3, vmax), np.full(3, amax))))
    assert timed.timing is not None and timed.timing.failed == ""
    # the same configurations: the tip on its path and G exactly as planned
    assert np.array_equal(timed.theta, planned.theta)
    assert np.array_equal(timed.tracking_error, planned.tracking_error) and np.array_equal(
        timed.residual, planned.residual
    )
    assert np.all(np.diff(timed.t) >= 0.999e-6)  # distinct log times (nanoseconds) for every sample
    # every sample within its limits
    assert np.all(np.abs(timed.theta_dot) <= vmax * (1 + SLACK))
    assert np.all(np.abs(timed.theta_ddot) <= amax * (1 + SLACK))
    # and between samples: the chords the log's joints imply, and the mean accelerations of its speeds
    dt = np.diff(timed.t)[:, None]
    assert np.all(np.abs(np.diff(timed.theta, axis=0)) <= vmax * (1 + SLACK) * dt)
    assert np.all(np.abs(np.diff(timed.theta_dot, axis=0)) <= amax * (1 + SLACK) * dt)
    assert timed.acceptable
    # never shorter than the joint path allows at full speed, never longer than a uniform slow-down
    joint_path = np.max(np.sum(np.abs(np.diff(planned.theta, axis=0)), axis=0))
    moving = timed.t[-1] - hold
    assert moving >= joint_path / vmax * (1 - 1e-6)
    assert timed.t[-1] <= _uniform_slowdown(planned, vmax, amax) * (1 + 1e-3) + hold + 1e-9
    assert abs(timed.timing.planned_duration - planned.t[-1]) < 1e-12


def test_check_mode_reports_the_planned_timing_and_keeps_it() -> None:
    planned = plan(_problem(np.array([0.5, 2.0]), 1.0, 0.0, None))
    checked = plan(_problem(np.array([0.5, 2.0]), 1.0, 0.0, Timing(np.full(3, 0.5), np.full(3, 2.0), None, "check")))
    assert np.array_equal(checked.t, planned.t) and not checked.acceptable
    kinds = {v.kind for v in checked.violations}
    assert "joint_speed" in kinds and checked.timing is not None and checked.timing.peak_velocity_ratio[0] > 1


def test_the_timed_example_through_the_console_script(tmp_path: Path) -> None:
    xjac = shutil.which("xjac")
    assert xjac
    log = tmp_path / "timed.mcap"
    done = subprocess.run(
        [xjac, "plan", str(TASKS / "switch_timed.yaml"), "-o", str(log), "--json"], capture_output=True, text=True
    )
    report = json.loads(done.stdout)
    assert done.returncode == 0 and report["verdict"] == "ok"
    assert max(report["timing"]["peak_velocity_ratio"]) <= 1 + SLACK
    assert max(report["timing"]["peak_acceleration_ratio"]) <= 1 + SLACK
    assert max(report["max_joint_speed"]) <= 2.0 * (1 + SLACK)
    # the log carries the retimed trajectory with its accelerations, and analyze judges it alike
    done = subprocess.run([xjac, "analyze", str(log), "--json"], capture_output=True, text=True)
    analysis = json.loads(done.stdout)
    assert (
        done.returncode == 0 and analysis["verdict"] == "ok" and abs(analysis["duration"] - report["duration"]) < 1e-9
    )
    # check mode: the planned timing breaks the limits: exit 3 with the violations listed
    text = (TASKS / "switch_timed.yaml").read_text()
    check = tmp_path / "check.yaml"
    check.write_text(text.replace("max_joint_acceleration: 8.0", "max_joint_acceleration: 8.0\n  mode: check"))
    done = subprocess.run([xjac, "plan", str(check), "--json"], capture_output=True, text=True)
    report = json.loads(done.stdout)
    assert done.returncode == 3 and {"joint_speed", "joint_acceleration"} <= {v["kind"] for v in report["violations"]}


def test_retime_without_both_limits_is_one_marked_line(tmp_path: Path) -> None:
    text = (TASKS / "switch_timed.yaml").read_text()
    task = tmp_path / "half.yaml"
    task.write_text(text.replace("  max_joint_acceleration: 8.0\n", "  mode: retime\n"))
    done = run_xjac("plan", str(task))
    assert done.returncode == 4
    [line] = done.stderr.strip().splitlines()
    assert "timing.mode: retime needs both" in line


def test_a_retimed_event_line_speaks_only_of_retimed_times() -> None:
    """An event line said `t = 1.239565 s: switch ... at t = 2.398369 s` (the planned time inside a
    retimed line): every time in a retimed message is on the retimed clock, the planned one only in
    the note, and a transition's length is its retimed length."""
    import re

    from xjac.task.entry import load_task

    run = plan(load_task(TASKS / "switch_timed.yaml").problem)
    switches = [e for e in run.events if type(e).__name__ == "Switch"]
    assert len(switches) == 2
    for event in run.events:
        body, note = event.message.rsplit(" (planned t = ", 1)
        assert note.endswith("; retimed)")
        for found in re.finditer(r"\bt = (-?\d+\.\d+) s", body):
            assert 0.0 <= float(found.group(1)) <= run.t[-1] + 1e-9, event.message
    for event in switches:
        assert f"at t = {event.time:.6f} s" in event.message
        if event.duration is not None:
            assert f"by a {event.duration:.6g} s transition" in event.message
            assert event.time + event.duration <= run.t[-1] + 1e-9


def test_the_timed_example_holds_its_limits_between_samples() -> None:
    """switch_timed's log implied 1.34 times the acceleration limit between two samples (joint 3:
    |theta'_{k+1} - theta'_k| / dt) with every sample at 1.0 and the verdict ok."""
    from xjac.task.entry import load_task

    run = plan(load_task(TASKS / "switch_timed.yaml").problem)
    dt = np.diff(run.t)[:, None]
    assert np.max(np.abs(np.diff(run.theta_dot, axis=0)) / dt) <= 8.0 * (1 + SLACK)
    assert np.max(np.abs(np.diff(run.theta, axis=0)) / dt) <= 2.0 * (1 + SLACK)
    assert run.acceptable and run.timing is not None and max(run.timing.peak_acceleration_ratio) <= 1 + SLACK


def test_limits_that_would_take_forever_keep_the_planned_timing_and_exit_3(tmp_path: Path) -> None:
    """max_joint_velocity 1e-12 stamped 88 of 101 samples at 2**63 ns with exit 0 (later: a traceback
    in the writer): a timing longer than MAX_DURATION is refused, the planned one checked (exit 3)."""
    from xjac.resolve.timing import MAX_DURATION

    task = tmp_path / "slow.yaml"
    task.write_text(
        (TASKS / "switch_timed.yaml").read_text().replace("max_joint_velocity: 2.0", "max_joint_velocity: 1.0e-12")
    )
    log = tmp_path / "slow.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json")
    assert done.returncode == 3 and "Traceback" not in done.stderr, done.stderr
    report = json.loads(done.stdout)
    assert f"more than {MAX_DURATION:g} s" in report["timing"]["failed"] and report["duration"] == 6.0
    assert "timing: not retimed" in done.stderr
    assert {v["kind"] for v in report["violations"]} >= {"joint_speed"}
    analyzed = run_xjac("analyze", str(log), "--json")
    assert analyzed.returncode == 3 and json.loads(analyzed.stdout)["verdict"] == "violations"


def test_a_stamp_the_retimed_run_carries_past_2038_writes_nothing(tmp_path: Path) -> None:
    """The --stamp bound is checked before planning with the planned duration (6 s; 10 s are left
    before 2038): slower limits make the retimed run longer, and the pair is refused whole."""
    task = tmp_path / "slower.yaml"
    task.write_text(
        (TASKS / "switch_timed.yaml").read_text().replace("max_joint_velocity: 2.0", "max_joint_velocity: 0.2")
    )
    log = tmp_path / "slower.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--ros2", "--stamp", "2038-01-19T03:13:57Z")
    assert done.returncode == 2, done.stderr
    assert "retimed run" in done.stderr and "nothing was written" in done.stderr
    assert not log.exists() and not list(tmp_path.glob("*.mcap")) and not list(tmp_path.glob(".*"))


def test_a_retimed_closed_path_still_finds_its_return() -> None:
    """The laps' returns are at planned times; a retimed run's samples are at new ones: its report
    said 'the run stopped before its first return' on a completed closed path."""
    from xjac.reporting.cyclicity import cyclicity
    from xjac.task.entry import load_task

    problem = load_task(TASKS / "switch_timed.yaml").problem
    run = plan(problem)
    entry = cyclicity(problem, run.t, run.theta, list(run.events))
    assert entry["closed"] and [r["lap"] for r in entry["returns"]] == [1]
    assert entry["returns"][0]["time"] == run.t[-1] < problem.path.duration
