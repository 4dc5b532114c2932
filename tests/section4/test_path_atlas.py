"""The atlas along the path of a URDF arm with one spare freedom (issue 38): the preimage count at
each path time and the start's branch followed to its first hit, before any plan runs.

`xjac atlas tasks/iiwa_fold.yaml` (the installed console script) predicts the fold the planner meets
(the planned hit's time within 1e-4 s, kind fold); on the Panda pose task (which plans to its end)
it says the start's branch reaches the end; Pinocchio puts every counted configuration at its
path pose to 1e-10, each with G = 0; a URDF task with more spare freedoms is refused in one line;
random lines and turns of the Panda's gripper (hypothesis) give the planner's verdict: a hit at
the planned time, or none."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from PIL import Image

import xjac
from tests.conftest import TASKS, examples, run_xjac
from xjac.errors import PlanningError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import SpatialChain, rotation_matrix
from xjac.paths import Line, PathSegment, Posed, TipPath
from xjac.resolve.branch.start import solve_start
from xjac.section4.path_atlas import AtlasTask, PathAtlas, path_atlas
from xjac.task.entry import load_task


def _atlas(problem: xjac.Problem, start: np.ndarray, grid: int) -> PathAtlas:
    """path_atlas of the problem's active constraint, as `xjac atlas` calls it."""
    chain = problem.chain
    assert isinstance(chain, SpatialChain)
    settings_ = problem.settings
    task = AtlasTask(
        chain,
        dict(problem.constraints),
        problem.path,
        problem.joint_limits,
        settings_.tolerance,
        settings_.singularity_threshold,
    )
    return path_atlas(task, problem.active, start, grid)


def _planned_hit(problem: object) -> float | None:
    run = xjac.plan(problem)  # type: ignore[arg-type]
    hits = [e for e in run.events if type(e).__name__ == "SingularityHit"]
    return float(hits[0].time) if hits else None


def test_the_atlas_of_the_iiwa_fold_predicts_the_fold_the_plan_meets() -> None:
    done = run_xjac("atlas", str(TASKS / "iiwa_fold.yaml"), "--grid", "11", "--json", timeout=600)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    hit = document["start_branch"]["first_hit"]
    assert hit is not None and hit["kind"] == "fold"
    planned = _planned_hit(load_task(TASKS / "iiwa_fold.yaml").problem)
    assert planned is not None and abs(planned - 0.923) < 1e-3  # the task's own comment
    assert abs(hit["time"] - planned) < 1e-4
    assert hit["window"][1] - hit["window"][0] <= 1e-5
    assert hit["sigma_min_J"] > 0.05  # J regular there: an algorithmic singularity, not a kinematic one
    assert document["start_branch"]["follows_the_whole_path"] is False
    counts = [c["preimages"] for c in document["counts"]]
    assert all(k >= 1 for k in counts[:10])
    assert "fold" in done.stderr


def test_the_atlas_of_the_panda_wrist_predicts_its_kinematic_singularity() -> None:
    """Joint 5 held at 90 deg: the wrist's own singular set, where J loses rank, at t = 1.7729 s."""
    done = run_xjac("atlas", str(TASKS / "panda_wrist.yaml"), "--grid", "11", "--json", timeout=600)
    assert done.returncode == 0, done.stderr
    hit = json.loads(done.stdout)["start_branch"]["first_hit"]
    planned = _planned_hit(load_task(TASKS / "panda_wrist.yaml").problem)
    assert hit is not None and hit["kind"] == "kinematic" and hit["sigma_min_J"] < 1e-3
    assert planned is not None and abs(hit["time"] - planned) < 1e-4
    assert "kinematic singularity at t = 1.7729" in done.stderr


def test_the_atlas_of_a_six_joint_tool_axis_task_predicts_its_fold() -> None:
    """example-robot-data's UR5 holding tool0's y axis (m = 5, one spare freedom: the spin)."""
    done = run_xjac("atlas", str(TASKS / "ur5_fold.yaml"), "--grid", "10", "--json", timeout=600)
    assert done.returncode == 0, done.stderr
    hit = json.loads(done.stdout)["start_branch"]["first_hit"]
    planned = _planned_hit(load_task(TASKS / "ur5_fold.yaml").problem)
    assert hit is not None and hit["kind"] == "fold" and planned is not None
    assert abs(hit["time"] - planned) < 1e-4


def test_the_counted_configurations_are_on_the_path_by_pinocchio() -> None:
    problem = load_task(TASKS / "iiwa_fold.yaml").problem
    start, _ = solve_start(problem)
    atlas = _atlas(problem, start, 5)
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "iiwa14.urdf"))
    data = model.createData()
    frame = model.getFrameId("iiwa_link_ee")
    checked = 0
    for count in atlas.counts:
        x = problem.path.reference(np.array([count.time]))[0][0]
        goal = pin.SE3(rotation_matrix(x[3:]), x[:3])
        for theta in count.roots:
            pin.framesForwardKinematics(model, data, theta)
            assert np.max(np.abs(pin.log6(goal.actInv(data.oMf[frame])).vector)) < 1e-10
            G = problem.constraint.value(Kinematics(problem.chain, theta[None]))
            assert np.max(np.abs(G)) < 1e-9
            checked += 1
    assert checked >= 5


def test_the_panda_pose_path_is_certified_from_its_start(tmp_path: Path) -> None:
    problem = load_task(TASKS / "panda_pose.yaml").problem
    assert _planned_hit(problem) is None and xjac.plan(problem).status == "completed"
    picture = tmp_path / "atlas.png"
    done = run_xjac(
        "atlas", str(TASKS / "panda_pose.yaml"), "--grid", "11", "--json", "--plot", str(picture), timeout=600
    )
    assert done.returncode == 0, done.stderr
    with Image.open(picture) as image:  # the count along the path and det J_e on the start's branch
        assert image.format == "PNG" and image.size[0] >= 600
    document = json.loads(done.stdout)
    assert document["start_branch"]["first_hit"] is None
    assert document["start_branch"]["follows_the_whole_path"] is True
    assert len(document["counts"]) == 11
    assert "without a hit" in done.stderr


def test_an_atlas_of_a_urdf_task_with_more_spare_freedoms_is_refused_in_one_line() -> None:
    done = run_xjac("atlas", str(TASKS / "panda_line.yaml"))
    assert done.returncode == 4
    assert done.stdout == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "one spare freedom (n - m = 1)" in lines[0] and "7 joints and 3 task rows" in lines[0]
    assert "Traceback" not in done.stderr


def test_a_urdf_atlas_over_its_time_limit_is_refused_before_it_starts() -> None:
    done = run_xjac("atlas", str(TASKS / "iiwa_fold.yaml"), "--grid", "400", "--max-seconds", "1")
    assert done.returncode == 4
    assert "--max-seconds" in done.stderr and "path times" in done.stderr
    assert done.stdout == ""


@settings(max_examples=examples(2, 6), deadline=None, suppress_health_check=[HealthCheck.too_slow])  # about 10 s each
@given(
    st.lists(st.floats(-0.35, 0.35), min_size=3, max_size=3),
    st.lists(st.floats(-1.5, 1.5), min_size=3, max_size=3),
)
@example(  # from a hunt of 14 random lines (seed 7): the plan stops at a fold at 0.80734 s, the atlas says so
    [0.08552546060881389, 0.3422721033773194, -0.1992839112350807],
    [-1.0193638984264664, 0.33761881281909245, -1.36817397611585],
)
@example(  # the same hunt: the plan's fold at 0.4878536 s; the atlas said 0.4875, the substep where its
    # first Newton step from 12.5 ms back failed (too long a step, not the branch's end): a refinement
    # now tries the failed time again from where it got to before it calls a hit
    [0.2618539183046531, 0.11355031683691763, -0.257868928934186],
    [1.0352229626236586, 1.3348445134349385, 1.2117503645877803],
)
def test_on_random_lines_and_turns_the_atlas_predicts_the_plans_first_hit(move: list[float], turn: list[float]) -> None:
    """The Panda's gripper from the pose task's start along a random line with a random turn: the
    atlas's first hit of the start's branch is the plan's (within 1e-4 s), or both have none."""
    base = load_task(TASKS / "panda_pose.yaml").problem
    start_pose = base.path.start
    R0 = rotation_matrix(start_pose[3:])
    R1 = rotation_matrix(np.array(turn)) @ R0
    geometry = Posed(Line(start_pose[:3], start_pose[:3] + np.array(move)), R0, R1)
    path = TipPath((PathSegment(geometry, 0.0, 1.0, "min_jerk"),))
    problem = replace(base, path=path, settings=replace(base.settings, rate=100.0))
    try:
        start, _ = solve_start(problem)
    except PlanningError:
        return  # no start on this path: nothing to predict
    run = xjac.plan(problem)
    hits = [e for e in run.events if type(e).__name__ == "SingularityHit"]
    atlas = _atlas(problem, start, 11)
    if atlas.hit is None:
        assert not hits or run.status != "stopped", (hits, run.status)
    else:
        assert hits, (atlas.hit, run.status)
        assert abs(hits[0].time - atlas.hit.time) < 1e-4  # the issue asks 1e-3; both agree to about 1e-6
        assert run.status == "stopped" and run.t[-1] <= atlas.hit.high + 1e-3


def _seven_revolute_joints(draw: st.DrawFn) -> str:
    """A random serial URDF of seven revolute joints (random origins, rpy and axes, limits +-2.8)."""
    coordinate, angle = st.floats(-0.3, 0.3), st.floats(-np.pi, np.pi)
    parts = ['<?xml version="1.0"?>', '<robot name="seven">', '  <link name="l0"/>']
    for k in range(1, 8):
        xyz = " ".join(repr(draw(coordinate)) for _ in range(2)) + f" {draw(st.floats(0.1, 0.35))!r}"
        rpy = " ".join(repr(draw(angle)) for _ in range(3))
        axis = np.array([draw(st.floats(-1, 1)) for _ in range(3)])
        axis = axis if np.linalg.norm(axis) > 0.2 else np.array([0.0, 0.0, 1.0])
        parts.append(f'  <link name="l{k}"/>')
        parts.append(
            f'  <joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{" ".join(repr(float(v)) for v in axis)}"/>'
            '<limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>'
        )
    parts.append('  <link name="tip"/>')
    parts.append(
        '  <joint name="tj" type="fixed"><parent link="l7"/><child link="tip"/><origin xyz="0 0 0.1"/></joint>'
    )
    return "\n".join([*parts, "</robot>"])


@pytest.mark.slow
@settings(
    max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
)
@given(st.data())
def test_on_random_seven_joint_chains_the_atlas_predicts_the_plans_first_hit(
    tmp_path: Path, data: st.DataObject
) -> None:
    """A random seven-joint URDF chain on a pose task (one spare freedom, joint centering) from a
    random configuration along a random line and turn: the atlas's first hit of the start's branch
    is the plan's (within 1e-3 s, as the issue asks), or both have none."""
    from xjac.problem import Initial, Problem, Settings
    from xjac.redundancy.constraints import Optimal
    from xjac.redundancy.criteria import JointCentering
    from xjac.task.urdf_read import read_urdf

    urdf = tmp_path / "seven.urdf"
    urdf.write_text(_seven_revolute_joints(data.draw))
    loaded = read_urdf(urdf, "tip")
    chain = replace(loaded.chain, frame="pose")
    theta0 = np.array(data.draw(st.lists(st.floats(-2.0, 2.0), min_size=7, max_size=7)))
    x0 = Kinematics(chain, theta0[None, :]).tip[0]
    move = np.array(data.draw(st.lists(st.floats(-0.15, 0.15), min_size=3, max_size=3)))
    turn = np.array(data.draw(st.lists(st.floats(-0.8, 0.8), min_size=3, max_size=3)))
    R0 = rotation_matrix(x0[3:])
    geometry = Posed(Line(x0[:3], x0[:3] + move), R0, rotation_matrix(turn) @ R0)
    problem = Problem(
        "seven",
        chain,
        TipPath((PathSegment(geometry, 0.0, 1.0, "min_jerk"),)),
        {"centred": Optimal(JointCentering(np.zeros(7), np.full(7, 2.8)), "minimize")},
        "centred",
        initial=Initial(guess=theta0),
        settings=Settings(rate=100.0),
        joint_limits=loaded.limits,
    )
    try:
        start, _ = solve_start(problem)
    except PlanningError:
        event("no start")
        return  # no start on this path: nothing to predict
    run = xjac.plan(problem)
    hits = [e for e in run.events if type(e).__name__ == "SingularityHit"]
    atlas = _atlas(problem, start, 11)
    event("hit predicted" if atlas.hit is not None else "no hit predicted")
    if atlas.hit is None:
        assert not hits or run.status != "stopped", (hits, run.status)
    else:
        assert hits, (atlas.hit, run.status)
        assert abs(hits[0].time - atlas.hit.time) < 1e-3
