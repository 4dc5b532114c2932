"""The planner's invariants over every chain kind (planar and spatial), on random tasks.

Each example is a real task file (and, for a spatial chain, a real URDF file) built by hypothesis,
loaded through the one task entry and planned. The checks are independent of xjac's formulas:

- the tip: Pinocchio's forward kinematics (spatial) or the closed form of tests/reference.py (planar);
- G = 0: the criterion's gradient projected on the null space of J by numpy's SVD
  (|(I - J^+ J) grad g| = |N^T grad g| for any orthonormal null basis N), J from Pinocchio or the
  closed form.

Verdict rule: exit 0 (run.acceptable) only when both hold at every sample; a run that is not
acceptable must say why (a hit, a violation or a stop).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, examples
from xjac.errors import XjacError
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

pin = pytest.importorskip("pinocchio")

pytestmark = pytest.mark.slow


def _planar_reference(links: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip and J of a planar chain by the closed form (independent of xjac.kinematics)."""
    phi = np.cumsum(theta, axis=-1)
    tip = np.stack([np.sum(links * np.cos(phi), -1), np.sum(links * np.sin(phi), -1)], -1)
    J = np.zeros(theta.shape[:-1] + (2, theta.shape[-1]))
    for k in range(theta.shape[-1]):
        J[..., 0, k] = -np.sum(links[k:] * np.sin(phi[..., k:]), -1)
        J[..., 1, k] = np.sum(links[k:] * np.cos(phi[..., k:]), -1)
    return tip, J


def _spatial_reference(urdf: Path, theta: np.ndarray, rows: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tip positions, tool rotations and the first `rows` rows of the world-aligned J, by Pinocchio."""
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId("tip", pin.FrameType.BODY)
    tips, rotations, Js = [], [], []
    for q in theta:
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        tips.append(np.array(data.oMf[frame].translation))
        rotations.append(np.array(data.oMf[frame].rotation))
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        Js.append(np.asarray(J).reshape(6, -1)[:rows])
    return np.array(tips), np.array(rotations), np.array(Js)


def _centering_gradient(theta: np.ndarray, center: np.ndarray, width: np.ndarray) -> np.ndarray:
    return 2.0 * (theta - center) / width**2


def _projected(J: np.ndarray, grad: np.ndarray) -> np.ndarray:
    """|(I - J^+ J) grad| per sample, by SVD."""
    out = []
    for Jk, gk in zip(J, grad, strict=True):
        _, s, vt = np.linalg.svd(Jk)
        rank = int(np.sum(s > 1e-12 * s[0]))
        N = vt[rank:].T
        out.append(np.linalg.norm(N.T @ gk))
    return np.array(out)


def _urdf(n: int, draw: st.DrawFn) -> str:
    """A random all-revolute URDF: consecutive joints a random offset apart, random rpy and axes."""
    parts = ['<?xml version="1.0"?>', '<robot name="random">', '  <link name="l0"/>']
    for k in range(1, n + 1):
        xyz = " ".join(repr(draw(st.floats(-0.4, 0.4))) for _ in range(3))
        rpy = " ".join(repr(draw(st.floats(-math.pi, math.pi))) for _ in range(3))
        parts.append(f'  <link name="l{k}"/>')
        parts.append(
            f'  <joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
            '<limit lower="-6.2" upper="6.2" effort="1" velocity="2"/></joint>'
        )
    parts.append('  <link name="tip"/>')
    parts.append(
        f'  <joint name="tj" type="fixed"><parent link="l{n}"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>'
    )
    return "\n".join(parts + ["</robot>"])


@st.composite
def tasks(draw: st.DrawFn, kind: str) -> tuple[str, str | None, int]:
    """(task YAML, URDF text or None, n) with a short line from the start's tip."""
    if kind == "planar":
        n = draw(st.integers(3, 6))
        links = [draw(st.floats(0.3, 1.5)) for _ in range(n)]
        mechanism = f"  links: {links}\n"
        urdf = None
        dimension = 2
    else:
        n = draw(st.integers(4, 7) if kind == "spatial" else st.integers(7, 8))
        urdf = _urdf(n, draw)
        mechanism = "  urdf: robot.urdf\n  tip: tip\n"
        dimension = 3
    joints = [round(draw(st.floats(-2.0, 2.0)), 3) for _ in range(n)]
    step = [round(draw(st.floats(-0.15, 0.15)), 3) for _ in range(dimension)]
    frame = {"planar": "", "spatial": "  frame: position\n", "pose": "  frame: pose\n"}[kind]
    turn = round(draw(st.floats(-0.3, 0.3)), 3)
    orientation = f"      orientation: {{to: {{rpy: [0, 0, {turn}]}}}}\n" if kind == "pose" else ""
    text = (
        f"name: random_{kind}\nmechanism:\n{mechanism}path:\n{frame}  segments:\n"
        f"    - line: {{by: {step}}}\n      duration: 1.0\n{orientation}"
        f"initial:\n  joints: {joints}\n"
        "redundancy:\n  constraints:\n    centred:\n      optimal:\n"
        "        criterion: {joint_centering: {}}\n        goal: minimize\n"
        "settings:\n  rate: 50\n  on_singularity: stop\n"
    )
    return text, urdf, n


def _write(tmp_path: Path, text: str, urdf: str | None) -> Path:
    """The task file (and its URDF beside it)."""
    if urdf is not None:
        (tmp_path / "robot.urdf").write_text(urdf)
    path = tmp_path / "task.yaml"
    path.write_text(text)
    return path


def _resolve_step(path: Path) -> None:
    """Replace `line: {by: d}` with `line: {to: start + d}` (start: the tip of initial.joints)."""
    import yaml

    task = yaml.safe_load(path.read_text())
    step = np.array(task["path"]["segments"][0]["line"].pop("by"))
    joints = np.array(task["initial"]["joints"], dtype=float)
    if "links" in task["mechanism"]:
        tip = _planar_reference(np.array(task["mechanism"]["links"]), joints)[0]
    else:
        tip = _spatial_reference(path.parent / "robot.urdf", joints[None, :])[0][0]
        if task["path"].get("frame") == "pose":  # the turn is about the start orientation's own frame
            start = _spatial_reference(path.parent / "robot.urdf", joints[None, :])[1][0]
            yaw = task["path"]["segments"][0]["orientation"]["to"]["rpy"][2]
            end = start @ np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
            task["path"]["segments"][0]["orientation"]["to"] = {"rpy": _rpy(end)}
    task["path"]["segments"][0]["line"]["to"] = (tip + step).tolist()
    path.write_text(yaml.safe_dump(task))


def _rpy(R: np.ndarray) -> list[float]:
    """URDF roll-pitch-yaw of a rotation matrix (away from pitch +-90 deg)."""
    return [float(np.arctan2(R[2, 1], R[2, 2])), float(np.arcsin(-R[2, 0])), float(np.arctan2(R[1, 0], R[0, 0]))]


@pytest.mark.parametrize("kind", ["planar", "spatial", "pose"])
@settings(max_examples=examples(8, 25), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_exit_0_only_when_the_tip_is_on_its_path_and_G_is_zero_at_every_sample(
    tmp_path: Path, kind: str, data: st.DataObject
) -> None:
    text, urdf, n = data.draw(tasks(kind))
    path = _write(tmp_path, text, urdf)
    _resolve_step(path)
    try:
        loaded = load_task(path)
    except XjacError:
        return  # out of reach or otherwise refused, with its own line (the bad-input tests check those)
    problem = loaded.problem
    try:
        run = plan(problem)
    except XjacError:
        return  # a start that cannot be projected: a marked error, not a silent answer
    assert np.all(np.isfinite(run.theta)) and np.all(np.isfinite(run.tip))
    for event in run.events:  # a joint at zero reads 0.0 in a message, never -0.0 (panda_post's start did)
        assert "-0.0," not in event.message and "-0.0]" not in event.message, event.message
    angle_error = np.zeros(run.t.size)
    if urdf is None:
        links = np.array(problem.chain.link_lengths)
        tips, J = _planar_reference(links, run.theta)
    else:
        tips, rotations, J = _spatial_reference(tmp_path / "robot.urdf", run.theta, problem.chain.m)
        if kind == "pose":
            from xjac.kinematics.spatial import rotation_matrix, rotation_vector

            turns = rotations @ np.swapaxes(rotation_matrix(run.target[:, 3:]), -1, -2)
            angle_error = np.linalg.norm(rotation_vector(turns), axis=-1)
    tip_error = np.linalg.norm(tips - run.target[:, : tips.shape[-1]], axis=-1) / problem.chain.reach
    criterion = problem.constraint.criterion  # type: ignore[attr-defined]
    projected = _projected(J, _centering_gradient(run.theta, criterion.center, criterion.width))
    if run.acceptable:
        assert run.status == "completed"
        assert np.max(tip_error) <= 10 * problem.settings.tolerance, np.max(tip_error)
        assert np.max(angle_error) <= 10 * problem.settings.tolerance, np.max(angle_error)
        assert np.max(projected) <= 1e-6, np.max(projected)
    else:
        assert run.singularities or run.violations or run.status != "completed"


def test_the_panda_line_example_holds_against_pinocchio() -> None:
    """tasks/panda_line.yaml: the tip on its line and G = 0 (checked by Pinocchio and SVD) at every sample."""
    loaded = load_task(TASKS / "panda_line.yaml")
    run = plan(loaded.problem)
    assert run.acceptable and run.status == "completed"
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "panda.urdf"))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp")
    worst = 0.0
    for q, target in zip(run.theta, run.target, strict=True):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        worst = max(worst, float(np.linalg.norm(data.oMf[frame].translation - target)))
    assert worst <= 1e-9 * loaded.problem.chain.reach


def test_a_start_at_a_joint_s_zero_is_said_without_a_minus_sign() -> None:
    """panda_post's start has panda_joint7 at -4e-17: its message said -0.0 (found comparing the
    sample runs' documents); now 0.0."""
    from tests.conftest import TASKS
    from xjac.resolve.branch.start import solve_start

    theta, events = solve_start(load_task(TASKS / "panda_post.yaml").problem)
    assert abs(theta[-1]) < 1e-9
    assert events[0].message.endswith(", 0.0]"), events[0].message
