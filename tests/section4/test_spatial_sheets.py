"""Sheets of a URDF arm with one spare freedom (issue 38): the self-motion through a pose and the
constraint's roots on it.

On the Panda pose task (7 joints, a pose: one spare freedom) `xjac sheets --at` the planner's start
pose traces closed self-motion curves; Pinocchio puts every traced point at the pose to 1e-10; every
reported root has G = 0 and the pose; the planner's own start is among them; and an independent
tracer written here (Pinocchio's Jacobian and pose error only: fixed steps along its null vector,
Newton back onto the pose) crosses G = 0 inside the joint limits only where a reported root is."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from tests.conftest import TASKS, run_xjac
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import quaternions
from xjac.resolve.branch.start import solve_start
from xjac.section4.self_motion import canonical, self_motion
from xjac.task.entry import load_task

PANDA = TASKS / "robots" / "panda.urdf"


@pytest.fixture(scope="module")
def panda_pose() -> tuple[object, np.ndarray, str]:
    problem = load_task(TASKS / "panda_pose.yaml").problem
    start, _ = solve_start(problem)
    frame = problem.chain.frames(start)[2]
    at = ",".join(repr(float(v)) for v in [*frame[:3, 3], *quaternions(frame[:3, :3])])
    return problem, start, at


def _pin_pose(q: np.ndarray) -> pin.SE3:
    model = pin.buildModelFromUrdf(str(PANDA))
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return data.oMf[model.getFrameId("panda_hand_tcp")]


def _independent_trace(start: np.ndarray, goal: pin.SE3, step: float = 0.004, limit: int = 6000) -> np.ndarray:
    """The self-motion through `start` by Pinocchio alone: predictor along J's null vector (sign kept),
    Newton on log6(goal^-1 pose) with J's pseudoinverse; until it comes back to the start."""
    model = pin.buildModelFromUrdf(str(PANDA))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp")

    def jacobian(q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        return np.asarray(pin.getFrameJacobian(model, data, frame, pin.LOCAL))

    q, previous, points = start.copy(), None, [start.copy()]
    for k in range(limit):
        null = np.linalg.svd(jacobian(q))[2][-1]
        if previous is not None and null @ previous < 0:
            null = -null
        previous = null
        q = q + step * null
        for _ in range(10):
            J = jacobian(q)
            error = pin.log6(goal.actInv(data.oMf[frame])).vector
            if np.max(np.abs(error)) < 1e-13:
                break
            q = q - np.linalg.pinv(J) @ error
        points.append(q.copy())
        if k > 10 and np.max(np.abs(np.remainder(q - start + np.pi, 2 * np.pi) - np.pi)) < 1.5 * step:
            break
    return np.array(points)


def test_sheets_on_the_panda_pose_trace_the_self_motion_and_find_the_start(panda_pose: tuple) -> None:
    problem, start, at = panda_pose
    done = run_xjac("sheets", str(TASKS / "panda_pose.yaml"), "--at", at, "--json", timeout=300)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout)
    assert document["components"] and all(c["closed"] for c in document["components"])
    roots = np.array([s["joints"] for s in document["solutions"]])
    inside = np.array([s["inside_limits"] for s in document["solutions"]])
    goal = _pin_pose(start)
    for theta in roots:
        assert np.max(np.abs(pin.log6(goal.actInv(_pin_pose(theta))).vector)) < 1e-9
        assert abs(float(problem.constraint.value(Kinematics(problem.chain, theta))[0])) < 1e-9
    assert np.min(np.max(np.abs(roots - start), axis=1)) < 1e-6  # the planner's own start is a root
    assert inside.sum() >= 1
    # every traced point at the pose, by Pinocchio
    components, _ = self_motion(problem.chain, problem.chain.task_value(start), start[None, :], 1e-11)
    for component in components:
        for theta in component.points[:: max(1, len(component.points) // 40)]:
            assert np.max(np.abs(pin.log6(goal.actInv(_pin_pose(theta))).vector)) < 1e-10


@pytest.mark.slow
def test_no_root_inside_the_limits_is_missed_against_an_independent_tracer(panda_pose: tuple) -> None:
    problem, start, at = panda_pose
    document = json.loads(run_xjac("sheets", str(TASKS / "panda_pose.yaml"), "--at", at, "--json", timeout=300).stdout)
    reported = np.array([s["joints"] for s in document["solutions"] if s["inside_limits"]])
    curve = _independent_trace(start, _pin_pose(start))
    assert len(curve) < 6000  # it closed
    limits = problem.joint_limits
    points = canonical(problem.chain, curve, limits)
    inside = np.all((points >= limits[:, 0]) & (points <= limits[:, 1]), axis=1)
    G = problem.constraint.value(Kinematics(problem.chain, points))[:, 0]
    jumps = np.max(np.abs(np.diff(points, axis=0)), axis=1) > math.pi
    crossings = np.flatnonzero((np.sign(G[:-1]) != np.sign(G[1:])) & ~jumps & inside[:-1] & inside[1:])
    assert len(crossings) >= 1  # the start's root at least
    for k in crossings:
        between = 0.5 * (points[k] + points[k + 1])
        assert np.min(np.max(np.abs(reported - between), axis=1)) < 0.02, (k, between)


def test_sheets_of_a_urdf_task_refuse_what_they_cannot_trace(tmp_path: Path) -> None:
    more = run_xjac("sheets", str(TASKS / "panda_line.yaml"), "--at", "0.4,0.2,0.4")
    assert (
        more.returncode == 4
        and "need one spare freedom (n - m = 1); this task has 7 joints and 3 task rows" in more.stderr
    )
    form = run_xjac("sheets", str(TASKS / "panda_pose.yaml"), "--at", "0.4,0.2,0.4")
    assert form.returncode == 4 and "expected X,Y,Z,ROLL,PITCH,YAW (radians) or X,Y,Z,QX,QY,QZ,QW" in form.stderr
    far = run_xjac("sheets", str(TASKS / "panda_pose.yaml"), "--at", "3,0,0,0,0,0")
    assert far.returncode == 4 and "out of reach" in far.stderr
    bad = run_xjac("sheets", str(TASKS / "panda_pose.yaml"), "--at", "nan,0,0,0,0,0")
    assert bad.returncode == 4 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
