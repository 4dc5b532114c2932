"""The one task entry (issue 34): a task read from its file and the same task read back from its
log's attachments (task text, URDF bytes) are the same Problem, for random URDF chains and for
the shipped planar tasks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS
from tests.kinematics.test_spatial import random_urdfs
from xjac.errors import InputError, ModelError, PlanningError
from xjac.kinematics.cache import Kinematics
from xjac.problem import Problem
from xjac.recording.reader import read_log
from xjac.recording.writer import write_run
from xjac.reporting.analysis import problem_from_log
from xjac.resolve.planner import plan
from xjac.task.entry import load_task


def _same_problem(a: Problem, b: Problem, seed: int) -> None:
    """Equal in everything a plan reads: names, method, settings, limits, the path at many times,
    the chain's task value and Jacobian and every constraint's G and dG/dtheta at random
    configurations."""
    assert (a.name, a.method, a.active, sorted(a.constraints)) == (b.name, b.method, b.active, sorted(b.constraints))
    assert (repr(a.settings), repr(a.timing), repr(a.initial)) == (repr(b.settings), repr(b.timing), repr(b.initial))
    assert (a.joint_limits is None) == (b.joint_limits is None)
    if a.joint_limits is not None:
        np.testing.assert_array_equal(a.joint_limits, b.joint_limits)
    assert (a.chain.n, a.chain.m, a.chain.reach) == (b.chain.n, b.chain.m, b.chain.reach)
    times = np.linspace(0.0, a.path.duration, 17)
    assert a.path.duration == b.path.duration
    for x, y in zip(a.path.reference(times), b.path.reference(times), strict=True):
        np.testing.assert_array_equal(x, y)
    theta = np.random.default_rng(seed).uniform(-2.5, 2.5, (8, a.chain.n))
    ka, kb = Kinematics(a.chain, theta), Kinematics(b.chain, theta)
    np.testing.assert_array_equal(a.chain.tip_of(ka), b.chain.tip_of(kb))
    np.testing.assert_array_equal(a.chain.jacobian_of(ka), b.chain.jacobian_of(kb))
    for name in a.constraints:
        np.testing.assert_array_equal(a.constraints[name].value(ka), b.constraints[name].value(kb))
        np.testing.assert_array_equal(a.constraints[name].jacobian(ka), b.constraints[name].jacobian(kb))
    assert len(a.obstacles) == len(b.obstacles)


def _round_trip(task: Path, log: Path) -> tuple[Problem, Problem]:
    loaded = load_task(task)
    run = plan(loaded.problem)
    write_run(run, log, loaded.text, loaded.resolved(), loaded.settings, loaded.problem, loaded.urdf)
    return loaded.problem, problem_from_log(read_log(log))


@pytest.mark.parametrize("name", ["four_link_line", "avoid_class2", "switch_timed", "panda_line", "figure1_pose"])
def test_a_shipped_task_and_its_log_give_one_problem(name: str, tmp_path: Path) -> None:
    from_file, from_log = _round_trip(TASKS / f"{name}.yaml", tmp_path / f"{name}.mcap")
    _same_problem(from_file, from_log, 0)


CRITERIA = ["{joint_centering: {}}", "{joint_limit_margin: {}}", "{manipulability: {}}"]


CONTINUOUS_LAST = (
    '<?xml version="1.0"?>\n<robot name="random">\n  <link name="l0"/>\n'
    + "".join(
        f'  <link name="l{i}"/>\n  <joint name="j{i}" type="{kind}"><parent link="l{i - 1}"/><child link="l{i}"/>'
        f'<origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/><axis xyz="0.0 0.0 1.0"/>{limit}</joint>\n'
        for i, kind, limit in [
            (k, "revolute", '<limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>') for k in (1, 2, 3)
        ]
        + [(4, "continuous", "")]
    )
    + '  <link name="tip"/>\n  <joint name="tip_joint" type="fixed"><parent link="l4"/><child link="tip"/>'
    '<origin xyz="0.0 0.0 0.0" rpy="0.1 -0.2 0.3"/></joint>\n</robot>'
)


@pytest.mark.slow
@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(drawn=random_urdfs(), criterion=st.sampled_from(CRITERIA), seed=st.integers(0, 2**16))
# drawn: joint centering with a continuous joint warned 'Mean of empty slice' (issue 35)
@example(drawn=(CONTINUOUS_LAST, 4), criterion=CRITERIA[0], seed=0)
def test_random_urdf_tasks_and_their_logs_give_one_problem(
    drawn: tuple[str, int], criterion: str, seed: int, tmp_path: Path
) -> None:
    text, moving = drawn
    assume(moving >= 4)
    (tmp_path / "arm.urdf").write_text(text)
    task = tmp_path / "arm.yaml"
    task.write_text(
        "mechanism: {urdf: arm.urdf, tip: tip}\n"
        "path: {frame: position, segments: [{hold: {}, duration: 0.2}]}\n"
        f"initial: {{joints: {[0.1] * moving}}}\n"
        f"redundancy: {{constraints: {{spare: {{optimal: {{criterion: {criterion}}}}}}}}}\n"
        "settings: {rate: 20}\n"
    )
    try:
        loaded = load_task(task)
        from_file, from_log = _round_trip(task, tmp_path / "arm.mcap")
    except (InputError, ModelError, PlanningError):
        assume(False)  # an arm the task refuses (singular start, a start off G = 0): nothing to compare
        raise
    assert from_file.name == loaded.problem.name == "arm"
    _same_problem(from_file, from_log, seed)
