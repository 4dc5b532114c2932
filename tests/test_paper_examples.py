"""The paper's examples as tests, with the paper's numbers, through the real task files."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import TASKS, write
from xjac.kinematics.cache import Kinematics
from xjac.problem import Initial, Settings
from xjac.redundancy.constraints import TipNormalThrough
from xjac.resolve.planner import plan
from xjac.task.entry import load_task


def problem_of(path: Path, **changes):  # noqa: ANN003, ANN201
    problem = load_task(path).problem
    return replace(problem, **changes) if changes else problem


def test_example_3_1_both_spellings_keep_theta2_equal_theta3() -> None:
    optimal = plan(problem_of(TASKS / "ex3_1_manipulability.yaml"))
    equality = plan(problem_of(TASKS / "ex3_1_manipulability.yaml", active="equal23"))
    for run in (optimal, equality):
        assert run.status == "completed"
        assert np.max(np.abs(run.theta[:, 1] - run.theta[:, 2])) < 1e-9
        assert np.max(run.tracking_error) < 1e-9
    np.testing.assert_allclose(optimal.theta, equality.theta, atol=1e-9)
    assert optimal.extremum == "maximum"


def test_example_3_1_the_planner_stays_on_the_branch_it_starts_on() -> None:
    # N^T grad g also vanishes on theta2 = -theta3: started there, the plan stays there.
    base = problem_of(TASKS / "ex3_1_manipulability.yaml")
    start = np.array([-0.2516546924825498, 1.7594127129703008, -1.7594127129702999])
    run = plan(replace(base, initial=Initial(joints=start)))
    assert np.max(np.abs(run.theta[:, 1] + run.theta[:, 2])) < 1e-9
    assert run.extremum == "maximum"


def test_example_3_1_closed_chain_is_an_algorithmic_singularity_at_the_base() -> None:
    run = plan(problem_of(TASKS / "ex3_1_closed_chain.yaml"))
    assert run.status == "stopped"
    [hit] = run.singularities
    assert hit.data["kind"] == "algorithmic"
    assert hit.time == pytest.approx(1.0, abs=1e-6)  # the linear path crosses the base at t = 1 s
    assert np.linalg.norm(hit.data["tip"]) < 1e-6
    np.testing.assert_allclose(hit.data["joints"][1:], [2 * np.pi / 3] * 2, atol=1e-6)  # a closed triangle
    assert hit.data["sigma_min_J"] > 0.5 / 3 and hit.data["sigma_min_Je"] < 1e-6  # relative to the reach 3
    assert run.t[-1] <= hit.time + 1e-9


def test_example_3_1_closed_chain_passes_when_told_to_continue() -> None:
    base = problem_of(TASKS / "ex3_1_closed_chain.yaml")
    run = plan(replace(base, settings=replace(base.settings, on_singularity="continue")))
    assert run.status == "completed" and run.t[-1] == pytest.approx(2.0)
    assert len(run.singularities) == 1 and run.singularities[0].data["passed"]
    assert np.max(np.abs(np.diff(run.theta, axis=0))) < 0.05  # no jump through the crossing
    assert np.max(run.residual) < 1e-9 and np.max(run.tracking_error) < 1e-9


def test_example_3_2_both_spellings_give_the_same_trajectory() -> None:
    normal = plan(problem_of(TASKS / "ex3_2_class4_obstacle.yaml"))
    distance = plan(problem_of(TASKS / "ex3_2_class4_obstacle.yaml", active="far_from_post"))
    assert normal.status == distance.status == "completed"
    np.testing.assert_allclose(normal.theta, distance.theta, atol=1e-8)
    # (xbar, 0) stays on the line through the tip normal to link 3
    chain = problem_of(TASKS / "ex3_2_class4_obstacle.yaml").chain
    G = TipNormalThrough(np.array([2.5, 0.0])).value(Kinematics(chain, distance.theta))
    assert np.max(np.abs(G)) < 1e-9
    assert distance.extremum == "maximum"


def test_example_3_2_algorithmic_singularity_is_where_G_and_sin_theta2_vanish() -> None:
    run = plan(problem_of(TASKS / "ex3_2_singular.yaml"))
    assert run.status == "stopped"
    [hit] = run.singularities
    assert hit.data["kind"] == "algorithmic" and hit.data["shape"] == "fold"
    theta = np.array(hit.data["joints"])
    assert abs(np.sin(theta[1])) < 1e-6
    chain = problem_of(TASKS / "ex3_2_singular.yaml").chain
    assert abs(TipNormalThrough(np.array([2.5, 0.0])).value(Kinematics(chain, theta))[0]) < 1e-9


@pytest.mark.parametrize(
    ("start", "end", "guess"),
    [([2.0, 0.0], [3.0, 0.0], [-0.5, 0.5, 0.5]), ([0.5, 0.0], [1.5, 0.0], [0.0, 2.8, 2.8])],
    ids=["stretched", "folded"],
)
def test_kinematic_singularities_are_reported_as_kinematic(tmp_path: Path, start, end, guess) -> None:  # noqa: ANN001
    task = write(
        tmp_path,
        "k.yaml",
        f"""
mechanism: {{links: [1.0, 1.0, 1.0]}}
path:
  start: {start}
  profile: linear
  segments: [{{line: {{to: {end}}}, duration: 1.0}}]
initial: {{auto: true, guess: {guess}}}
redundancy:
  constraints: {{equal23: {{joint_equality: {{joints: [2, 3]}}}}}}
settings: {{rate: 100}}
""",
    )
    run = plan(problem_of(task))
    assert run.status == "stopped"
    assert [hit.data["kind"] for hit in run.singularities] == ["kinematic"]
    hit = run.singularities[0]
    # stretched: at the reach (t = 1 s); folded: theta2 = theta3 = pi puts the tip at radius 1 (t = 0.5 s)
    assert hit.time == pytest.approx(1.0 if start[0] == 2.0 else 0.5, abs=1e-6)
    assert np.all(np.isfinite(run.theta_dot))


def test_a_ten_second_path_ends_without_drift() -> None:
    base = problem_of(TASKS / "ex3_1_manipulability.yaml")
    from xjac.paths import Line, PathSegment, TipPath

    line = Line(np.array([2.0, 0.5]), np.array([0.5, 2.0]))
    run = plan(replace(base, path=TipPath((PathSegment(line, 0.0, 10.0),)), settings=Settings(rate=1000)))
    assert run.samples == 10001
    assert run.tracking_error[-1] < 1e-9 and run.residual[-1] < 1e-9
    assert np.max(run.tracking_error) < 1e-9 and np.max(run.residual) < 1e-9


def test_four_link_chain_resolves_two_redundant_freedoms() -> None:
    run = plan(problem_of(TASKS / "four_link_line.yaml"))
    assert run.status == "completed"
    assert np.max(run.tracking_error) < 1e-9 and np.max(run.residual) < 1e-9
    assert run.theta.shape[1] == 4
