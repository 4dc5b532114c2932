"""Theorem 3.2 on random spatial chains (URDFs of 4 to 8 revolute joints, position and pose tasks):
with J of full rank, det J_e = det B sqrt(det J J^T) with B = (dG/dtheta) N, so J_e is singular
exactly when (dG/dtheta) P loses rank (P = N N^T the null-space projector); and the rank of
(dG/dtheta) P is the rank of B."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import sigma_min_J
from xjac.redundancy.constraints import JointEquality, JointHeld, Optimal, Stack, extended_jacobian
from xjac.redundancy.criteria import JointCentering, Manipulability, ObstacleClearance, WeightedSum
from xjac.redundancy.link_line import AxisLineDistance
from xjac.singularities.measures import reduced_constraint_matrix
from xjac.task.urdf_read import read_urdf


@st.composite
def revolute_urdfs(draw: st.DrawFn) -> tuple[str, int]:
    """A random serial URDF of 4..8 revolute joints (fixed joints between some), random origins,
    rpy and axes."""
    count = draw(st.integers(4, 8))
    number = st.floats(-0.5, 0.5, allow_nan=False)
    angle = st.floats(-3.1, 3.1, allow_nan=False)
    parts = ['<?xml version="1.0"?>', '<robot name="r">', '<link name="l0"/>']
    link = moving = 0
    while moving < count:
        fixed = draw(st.integers(0, 5)) == 0
        xyz = " ".join(repr(draw(number)) for _ in range(3))
        rpy = " ".join(repr(draw(angle)) for _ in range(3))
        axis = [draw(st.floats(-1, 1, allow_nan=False)) for _ in range(3)]
        axis_text = " ".join(map(repr, axis if np.linalg.norm(axis) > 0.1 else [0.0, 0.0, 1.0]))
        link += 1
        body = "" if fixed else f'<axis xyz="{axis_text}"/><limit lower="-3" upper="3" effort="1" velocity="1"/>'
        parts.append(f'<link name="l{link}"/>')
        parts.append(
            f'<joint name="j{link}" type="{"fixed" if fixed else "revolute"}"><parent link="l{link - 1}"/>'
            f'<child link="l{link}"/><origin xyz="{xyz}" rpy="{rpy}"/>{body}</joint>'
        )
        moving += not fixed
    parts.append('<link name="tip"/>')
    parts.append(
        f'<joint name="t" type="fixed"><parent link="l{link}"/><child link="tip"/><origin xyz="0.1 0 0.05"/></joint>'
    )
    parts.append("</robot>")
    return "\n".join(parts), count


def _constraints(n: int, r: int) -> list:
    centering = JointCentering(np.full(n, 0.2), np.ones(n))
    clearance = ObstacleClearance("line", np.array([0.3, 0.1, 0.0]), np.array([0.0, 0.3, 1.0]), tuple(range(1, n + 1)))
    out = [
        Optimal(centering, "minimize"),
        Optimal(Manipulability()),
        Optimal(WeightedSum(((1.0, clearance), (0.5, Manipulability())))),
        Stack(tuple(JointHeld(k + 1, 0.1 * k) if k % 2 else JointEquality((k + 1, k + 2)) for k in range(r))),
    ]
    if r == 1:
        out.append(Optimal(AxisLineDistance(n, np.array([0.2, -0.1, 0.4]), np.array([1.0, 0.2, 0.1]))))
    return out


@pytest.mark.slow
@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.large_base_example],
)
@given(revolute_urdfs(), st.sampled_from(["position", "pose"]), st.integers(0, 2**32 - 1))
def test_det_Je_factors_through_the_reduced_matrix_on_random_spatial_chains(
    tmp_path: Path, drawn: tuple[str, int], frame: str, seed: int
) -> None:
    text, n = drawn
    m = 3 if frame == "position" else 6
    if n <= m:
        event("skipped: no redundancy (a pose task of at most 6 joints)")
        return
    path = tmp_path / "random.urdf"
    path.write_text(text)
    chain = replace(read_urdf(path, "tip").chain, frame=frame)
    theta = np.random.default_rng(seed).uniform(-2.5, 2.5, (4, n))
    kin = Kinematics(chain, theta)
    full = sigma_min_J(kin.J) > 1e-3 * chain.reach
    if not np.any(full):
        return
    kin = Kinematics(chain, theta[full])
    event(f"checked: {frame}, redundancy {n - m}")
    gram = np.linalg.det(kin.J @ np.swapaxes(kin.J, -1, -2))
    P = kin.N @ np.swapaxes(kin.N, -1, -2)
    for constraint in _constraints(n, n - m):
        J_e = extended_jacobian(constraint, kin)
        B = reduced_constraint_matrix(constraint, kin)
        expected = np.linalg.det(B) * np.sqrt(np.maximum(gram, 0.0))
        scale = np.prod(np.linalg.norm(J_e, axis=-1), axis=-1)  # Hadamard's bound on |det J_e|
        np.testing.assert_allclose(np.linalg.det(J_e), expected, atol=1e-9 * np.max(scale), rtol=1e-8)
        D = constraint.jacobian(kin)
        np.testing.assert_array_equal(
            np.linalg.matrix_rank(D @ P, tol=1e-9 * np.max(np.abs(D))),
            np.linalg.matrix_rank(B, tol=1e-9 * np.max(np.abs(D))),
        )
