"""Spatial chains from URDF against Pinocchio (the field's library) and against central differences.

Every random chain is written as a real URDF file and read by both xjac and Pinocchio, so the
oracle checks the reader (origins, rpy, axes, fixed joints folded, prismatic joints) as well as the
kinematics. Pinocchio is a test dependency only.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, central_difference
from xjac.errors import InputError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import rotation_matrix, rotation_vector
from xjac.task.urdf_read import read_urdf

pin = pytest.importorskip("pinocchio")

ROBOTS = [
    ("panda.urdf", "panda_hand_tcp"),
    ("iiwa14.urdf", "iiwa_link_ee"),
    ("figure1.urdf", "tool"),
    ("figure1.urdf", "wrist_center"),
]


def pinocchio_pose_and_jacobian(urdf: Path, tip: str, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tip position, the 3 x n world-aligned position Jacobian, and the joint placements, by Pinocchio."""
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    n = q.size
    q = np.concatenate([q, np.zeros(model.nq - n)])  # joints past the tip frame (figure1's wrist) do not move it
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    frame = model.getFrameId(tip)
    J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
    joints = np.array([data.oMi[i].translation for i in range(1, model.njoints)])[:n]
    return np.array(data.oMf[frame].translation), np.array(J[:3, :n]), joints


@pytest.mark.parametrize(("robot", "tip"), ROBOTS)
def test_shipped_robots_match_pinocchio(robot: str, tip: str) -> None:
    path = TASKS / "robots" / robot
    loaded = read_urdf(path, tip)
    rng = np.random.default_rng(7)
    low, high = loaded.limits[:, 0], loaded.limits[:, 1]
    for q in rng.uniform(low, high, (20, loaded.chain.n)):
        position, J, joints = pinocchio_pose_and_jacobian(path, tip, q)
        kin = Kinematics(loaded.chain, q)
        np.testing.assert_allclose(kin.tip, position, atol=1e-12)
        np.testing.assert_allclose(kin.J, J, atol=1e-12)
        np.testing.assert_allclose(kin.positions[:-1], joints, atol=1e-12)


def _rpy_text(values: list[float]) -> str:
    return " ".join(repr(v) for v in values)


@st.composite
def random_urdfs(draw: st.DrawFn) -> tuple[str, int]:
    """A random serial URDF: 1..8 moving joints (revolute, continuous, prismatic) with fixed joints
    between some of them, random origins, rpy and (non-unit) axes. Returns (text, moving joints)."""
    count = draw(st.integers(1, 8))
    coordinate = st.floats(-0.6, 0.6, allow_nan=False)
    angle = st.floats(-math.pi, math.pi, allow_nan=False)
    parts = ['<?xml version="1.0"?>', '<robot name="random">', '  <link name="l0"/>']
    link, moving = 0, 0
    while moving < count:
        kind = draw(st.sampled_from(["revolute", "revolute", "continuous", "prismatic", "fixed"]))
        xyz = [draw(coordinate) for _ in range(3)]
        rpy = [draw(angle) for _ in range(3)]
        axis = [draw(st.floats(-1, 1, allow_nan=False)) for _ in range(3)]
        if np.linalg.norm(axis) < 0.1:
            axis = [0.0, 0.0, 1.0]
        link += 1
        limit = '<limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>' if kind in ("revolute", "prismatic") else ""
        axis_text = f'<axis xyz="{_rpy_text(axis)}"/>' if kind != "fixed" else ""
        parts.append(f'  <link name="l{link}"/>')
        parts.append(
            f'  <joint name="j{link}" type="{kind}"><parent link="l{link - 1}"/><child link="l{link}"/>'
            f'<origin xyz="{_rpy_text(xyz)}" rpy="{_rpy_text(rpy)}"/>{axis_text}{limit}</joint>'
        )
        moving += kind != "fixed"
    tip_xyz = [draw(coordinate) for _ in range(3)]
    parts.append('  <link name="tip"/>')
    parts.append(
        f'  <joint name="tip_joint" type="fixed"><parent link="l{link}"/><child link="tip"/>'
        f'<origin xyz="{_rpy_text(tip_xyz)}" rpy="0.1 -0.2 0.3"/></joint>'
    )
    parts.append("</robot>")
    return "\n".join(parts), count


def _pinocchio_q(model: object, theta: np.ndarray) -> np.ndarray:
    """Pinocchio's configuration of joint values theta: a continuous joint takes (cos, sin)."""
    q = []
    for joint, value in zip(list(model.joints)[1:], theta, strict=True):  # type: ignore[attr-defined]
        q += [math.cos(value), math.sin(value)] if joint.nq == 2 else [value]
    return np.array(q)


@pytest.mark.slow
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(random_urdfs(), st.integers(0, 2**32 - 1))
def test_random_chains_match_pinocchio_and_their_derivatives_match_differences(
    tmp_path: Path, drawn: tuple[str, int], seed: int
) -> None:
    text, n = drawn
    path = tmp_path / "random.urdf"
    path.write_text(text)
    chain = read_urdf(path, "tip").chain
    assert chain.n == n
    theta = np.random.default_rng(seed).uniform(-2.0, 2.0, n)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    q = _pinocchio_q(model, theta)
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    frame = model.getFrameId("tip", pin.FrameType.BODY)
    J = np.asarray(pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)).reshape(6, n)
    kin = Kinematics(chain, theta)
    np.testing.assert_allclose(kin.tip, data.oMf[frame].translation, atol=1e-12)
    np.testing.assert_allclose(kin.J, J[:3], atol=1e-12)
    # the derivatives the extended Jacobian needs, against central differences of the level below
    np.testing.assert_allclose(kin.J, central_difference(chain.task_value, theta), atol=1e-8)
    np.testing.assert_allclose(kin.H, central_difference(lambda t: Kinematics(chain, t).J, theta), atol=1e-8)
    np.testing.assert_allclose(kin.T, central_difference(lambda t: Kinematics(chain, t).H, theta), atol=1e-8)
    # the pose task (m = 6): the angular rows against Pinocchio, the whole J against the SO(3) log map
    posed = replace(chain, frame="pose")
    kin6 = Kinematics(posed, theta)
    np.testing.assert_allclose(kin6.J, J, atol=1e-12)
    np.testing.assert_allclose(rotation_matrix(kin6.tip[3:]), data.oMf[frame].rotation, atol=1e-12)
    moved = central_difference(lambda t: posed.task_difference(posed.task_value(t), kin6.tip), theta)
    np.testing.assert_allclose(kin6.J, moved, atol=1e-8)
    np.testing.assert_allclose(kin6.H, central_difference(lambda t: Kinematics(posed, t).J, theta), atol=1e-8)
    np.testing.assert_allclose(kin6.T, central_difference(lambda t: Kinematics(posed, t).H, theta), atol=1e-8)
    # Tp made alone (no T asked for: the position rows only) is T's position rows
    np.testing.assert_array_equal(Kinematics(posed, theta).Tp, kin6.T[..., :3, :, :, :])


@pytest.mark.parametrize(("robot", "tip"), ROBOTS)
def test_jacobian_derivatives_match_pinocchio_time_variation(robot: str, tip: str) -> None:
    """sum_l dJ/dtheta_l v_l (our H contracted with a joint velocity) against Pinocchio's dJ/dt
    (computeJointJacobiansTimeVariation, the frame Jacobian's time variation, world-aligned at the tip)."""
    path = TASKS / "robots" / robot
    chain = read_urdf(path, tip).chain
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    frame = model.getFrameId(tip)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, v = rng.uniform(-2, 2, chain.n), rng.normal(size=chain.n)
        rest = np.zeros(model.nq - chain.n)  # joints past the tip frame (figure1's wrist) do not move it
        pin.computeJointJacobiansTimeVariation(model, data, np.concatenate([q, rest]), np.concatenate([v, rest]))
        pin.updateFramePlacements(model, data)
        dJ = np.array(pin.getFrameJacobianTimeVariation(model, data, frame, pin.LOCAL_WORLD_ALIGNED))[:, : chain.n]
        np.testing.assert_allclose(np.einsum("akl,l->ak", Kinematics(chain, q).H, v), dJ[:3], atol=1e-12)
        posed = Kinematics(replace(chain, frame="pose"), q)  # the angular rows too (m = 6)
        np.testing.assert_allclose(np.einsum("akl,l->ak", posed.H, v), dJ, atol=1e-12)


BAD_URDFS = {
    "mimic": (
        '<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint>\n'
        '<joint name="j2" type="continuous"><parent link="b"/><child link="c"/><mimic joint="j1"/></joint></robot>',
        "mimics 'j1', which moves on the chain",
    ),
    "floating": (
        '<robot name="r"><link name="a"/><link name="b"/>\n'
        '<joint name="f" type="floating"><parent link="a"/><child link="b"/></joint></robot>',
        "a floating joint is not a serial chain's joint",
    ),
    "no path": (
        '<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="j1" type="continuous"><parent link="a"/><child link="b"/></joint></robot>',
        "no moving joint between the base",
    ),
    "entity": (
        '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY big "x">]><robot name="&big;"><link name="a"/></robot>',
        "an entity declaration: URDF entities are not read",
    ),
    "broken": ('<robot name="r"><link name="a">', "not well-formed XML"),
    "zero axis": (
        '<robot name="r"><link name="a"/><link name="b"/>\n'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/></joint></robot>',
        "axis: must not be the zero vector",
    ),
    "no limit": (
        '<robot name="r"><link name="a"/><link name="b"/>\n'
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>',
        "needs <limit lower upper>",
    ),
    "nan origin": (
        '<robot name="r"><link name="a"/><link name="b"/>\n'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/><origin xyz="nan 0 0"/></joint></robot>',
        "expected 3 numbers",
    ),
}


@pytest.mark.parametrize("case", BAD_URDFS)
def test_bad_urdfs_are_refused_with_a_line_in_the_urdf(tmp_path: Path, case: str) -> None:
    text, expected = BAD_URDFS[case]
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    tip = "c" if case in ("mimic", "no path") else "b" if case != "entity" else "a"
    with pytest.raises(InputError) as caught:
        read_urdf(path, tip)
    line = caught.value.lines()[0]
    assert line.startswith(f"{path}:"), line
    assert expected in line
    assert "&big;" not in line or case != "entity"


def test_a_tip_not_in_the_urdf_names_the_links(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no link named 'hand'"):
        read_urdf(TASKS / "robots" / "panda.urdf", "hand")


@given(st.binary(max_size=400))
@settings(max_examples=200, deadline=None)
@example(b"<robot>")
@example(b'<?xml version="1.0"?><!DOCTYPE r SYSTEM "file:///etc/passwd"><robot/>')
def test_damaged_urdf_bytes_are_refused_or_read_never_crash(raw: bytes) -> None:
    """Random bytes and truncated URDFs: an InputError or a chain, nothing else."""
    full = (TASKS / "robots" / "iiwa14.urdf").read_bytes()
    for data in (raw, full[: len(raw) * 7]):
        try:
            read_urdf(Path("x.urdf"), "iiwa_link_ee", raw=data)
        except InputError as error:
            assert error.lines()[0].startswith("x.urdf:")


@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
@settings(max_examples=300, deadline=None)
@example([math.pi, 0.0, 0.0])
@example([0.0, 0.0, 0.0])
@example([1e-9, -2e-9, 0.0])
def test_the_log_map_inverts_the_exponential(vector: list[float]) -> None:
    """rotation_vector(rotation_matrix(v)) = v for |v| < pi (and the same rotation at |v| = pi)."""
    v = np.array(vector)
    R = rotation_matrix(v)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    back = rotation_vector(R)
    np.testing.assert_allclose(rotation_matrix(back), R, atol=1e-12)
    if np.linalg.norm(v) < math.pi - 1e-6:
        np.testing.assert_allclose(back, v, atol=1e-12)
