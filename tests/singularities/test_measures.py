"""Theorem 3.2 and the kinds of singularity."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import CHAINS, TASKS, UNIT3, configurations
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.linalg import sigma_min_J
from xjac.redundancy.constraints import JointEquality, Optimal, Stack, TipNormalThrough, extended_jacobian
from xjac.redundancy.criteria import JointCentering, LinkLineDistance, Sin2
from xjac.redundancy.projection import project
from xjac.singularities.measures import kind_of, measures, reduced_constraint_matrix

#: with a tip orientation (m = 3): the 3 x n task Jacobian in J_e and in N
ORIENTED = [
    Chain(np.array([1.0, 0.8, 0.6, 0.4]), orientation=True),
    Chain(np.array([0.5, 1.2, 0.9, 0.7, 0.3]), orientation=True),
    Chain(np.full(6, 0.3), orientation=True),
]
ALL_CHAINS = CHAINS + ORIENTED


def constraints_for(n: int, chain: Chain | None = None) -> list:
    if chain is not None and chain.orientation:
        free = chain.redundancy
        stack = Stack(tuple(JointEquality((i + 1, i + 2)) for i in range(free)))
        centering = Optimal(JointCentering(np.full(n, 0.3), np.ones(n)), "minimize")
        return [centering, Optimal(Sin2()), JointEquality((2, 3)) if free == 1 else stack]
    if n == 3:
        return [
            Optimal(Sin2()),
            JointEquality((2, 3)),
            TipNormalThrough(np.array([2.5, 0.0])),
            Optimal(LinkLineDistance(3, np.array([2.5, 0.0]))),
        ]
    return [Optimal(Sin2())]


@settings(max_examples=80, deadline=None)
@given(st.integers(0, len(ALL_CHAINS) - 1), st.data())
def test_theorem_3_2_det_Je_factors_through_the_reduced_matrix(k: int, data: st.DataObject) -> None:
    # With J of full rank, [J; dG] [J^+ N] = [[I, 0], [A, B]] (eq. 3.6), and det [J^+ N] =
    # 1 / sqrt(det J J^T) for the oriented orthonormal N, so
    #     det J_e = det B * sqrt(det J J^T):
    # J_e is singular exactly when B = (dG/dtheta) N is (Theorem 3.2); with a tip orientation the
    # same holds for the 3 x n task Jacobian (m = 3).
    chain = ALL_CHAINS[k]
    theta = data.draw(configurations(chain.n, 4))
    kin = Kinematics(chain, theta)
    full_rank = sigma_min_J(kin.J) > 1e-4
    if not np.any(full_rank):
        return
    kin = Kinematics(chain, theta[full_rank])
    for constraint in constraints_for(chain.n, chain):
        J_e = extended_jacobian(constraint, kin)
        B = reduced_constraint_matrix(constraint, kin)
        gram = np.linalg.det(kin.J @ np.swapaxes(kin.J, -1, -2))
        expected = np.linalg.det(B) * np.sqrt(np.maximum(gram, 0.0))
        np.testing.assert_allclose(np.linalg.det(J_e), expected, atol=1e-9, rtol=1e-9)


def test_example_3_2_algorithmic_singularities_are_where_G_and_sin_theta2_vanish() -> None:
    # Solve G = 0 with theta2 = 0 (links 1 and 2 straight): J has full rank, J_e is singular.
    point = np.array([2.5, 0.0])
    constraint = TipNormalThrough(point)
    rng = np.random.default_rng(2)
    found = 0
    for _ in range(40):
        theta1, theta3 = rng.uniform(-3, 3, 2)
        # G(theta1, 0, theta3) = 0 is one equation in theta1 for fixed theta3: bisection-free Newton.
        for _ in range(50):
            theta = np.array([theta1, 0.0, theta3])
            g = constraint.value(Kinematics(UNIT3, theta))[0]
            dg = constraint.jacobian(Kinematics(UNIT3, theta))[0, 0]
            if abs(dg) < 1e-9:
                break
            theta1 -= g / dg
        theta = np.array([theta1, 0.0, theta3])
        kin = Kinematics(UNIT3, theta)
        if abs(constraint.value(kin)[0]) > 1e-12 or sigma_min_J(kin.J) < 1e-3:
            continue
        found += 1
        m = measures(constraint, kin)
        assert m["sigma_min_Je"] < 1e-9
        assert kind_of(float(m["sigma_min_J"]), 1e-3) == "algorithmic"
    assert found > 10


def test_the_closed_chain_is_an_algorithmic_singularity_of_theta2_equals_theta3() -> None:
    theta = np.array([np.pi / 3, 2 * np.pi / 3, 2 * np.pi / 3])
    kin = Kinematics(UNIT3, theta)
    np.testing.assert_allclose(kin.tip, 0.0, atol=1e-15)
    m = measures(JointEquality((2, 3)), kin)
    assert m["sigma_min_Je"] < 1e-12 and m["sigma_min_J"] > 0.5 / 3  # relative to the reach


def test_a_stretched_arm_is_kinematic() -> None:
    kin = Kinematics(UNIT3, np.array([0.2, 0.0, 0.0]))
    m = measures(Optimal(Sin2()), kin)
    assert kind_of(float(m["sigma_min_J"]), 1e-3) == "kinematic"
    assert np.isfinite(m["sigma_min_Je"]) and np.isfinite(m["det_Je"])


def test_theorem_3_2_on_the_sheets_of_theta2_equals_theta3_via_project() -> None:
    # Points solved onto the constraint with the tip near the base: the reduced matrix and J_e
    # become singular together as the tip approaches the base.
    theta, error = project(UNIT3, JointEquality((2, 3)), np.array([1e-7, 0.0]), np.array([[0.9, 2.2, 2.2]]), 1e-12)
    kin = Kinematics(UNIT3, theta)
    assert error[0] < 1e-12
    assert abs(np.linalg.det(reduced_constraint_matrix(JointEquality((2, 3)), kin))) < 1e-5


def test_a_branch_lost_where_j_e_is_regular_is_not_called_a_singularity(monkeypatch: pytest.MonkeyPatch) -> None:
    """When continuation cannot go on (here: its step budget is cut to 3 on a regular branch), the
    trace ends `lost` with no hit, and the plan says `lost` (exit 3), never `near`."""

    import xjac.resolve.branch.continuation as continuation
    from xjac.resolve.branch.continuation import Branch, start_node, trace
    from xjac.resolve.branch.start import solve_start
    from xjac.resolve.planner import plan
    from xjac.task.entry import load_task

    problem = load_task(TASKS / "ex3_1_manipulability.yaml").problem
    theta, _ = solve_start(problem)
    branch = Branch(problem.chain, problem.constraint, problem.path.segments[0].geometry)
    monkeypatch.setattr(continuation, "MAX_NODES", 3)
    found = trace(branch, start_node(branch, theta, 0.0), 1e-3, True)
    assert found.ended == "lost" and found.hits == [] and "continuation steps" in found.lost
    run = plan(problem)
    assert run.status == "stopped" and not run.singularities
    [lost] = [e for e in run.events if e.kind == "lost"]
    assert lost.data["sigma_min_Je"] > 1e-3
