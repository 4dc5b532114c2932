"""Constraints: the paper's G functions, rows dG/dtheta against central differences."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import CHAINS, UNIT3, central_difference, configurations
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import null_projector, sigma_min_J
from xjac.redundancy.constraints import JointEquality, Optimal, Stack, TipNormalThrough, extended_jacobian
from xjac.redundancy.criteria import LinkLineDistance, Manipulability, Sin2
from xjac.redundancy.projection import project


def regular(chain, theta):  # noqa: ANN001, ANN202
    return theta[sigma_min_J(Kinematics(chain, theta).J) > 1e-3]


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_three_bar_rows_match_central_differences(data: st.DataObject) -> None:
    theta = regular(UNIT3, data.draw(configurations(3, 4)))
    constraints = [
        Optimal(Sin2()),
        Optimal(Manipulability(), "maximize"),
        Optimal(LinkLineDistance(3, np.array([2.5, 0.0]))),
        JointEquality((2, 3)),
        TipNormalThrough(np.array([2.5, 0.0])),
    ]
    for constraint in constraints:
        row = constraint.jacobian(Kinematics(UNIT3, theta))
        numeric = central_difference(lambda t: constraint.value(Kinematics(UNIT3, t)), theta)
        np.testing.assert_allclose(row, numeric, rtol=1e-5, atol=2e-6, err_msg=type(constraint).__name__)


@settings(max_examples=30, deadline=None)
@given(st.integers(2, len(CHAINS) - 1), st.data())
def test_optimal_rows_for_longer_chains_are_the_frozen_frame_derivative(k: int, data: st.DataObject) -> None:
    # For n > 3, dG/dtheta is the derivative of W^T P(theta) grad g with W = N(theta0) held fixed.
    chain = CHAINS[k]
    criterion = Sin2()
    for theta0 in regular(chain, data.draw(configurations(chain.n, 3))):
        kin = Kinematics(chain, theta0)
        W = kin.N

        def frozen(t: np.ndarray) -> np.ndarray:
            k_t = Kinematics(chain, t)
            return W.T @ null_projector(k_t.J) @ criterion.gradient(k_t)

        np.testing.assert_allclose(Optimal(criterion).jacobian(kin), central_difference(frozen, theta0), atol=1e-6)
        np.testing.assert_allclose(Optimal(criterion).value(kin), frozen(theta0), atol=1e-12)


@settings(max_examples=50, deadline=None)
@given(configurations(3, 4), st.floats(1.0, 4.0))
def test_tip_normal_through_is_the_papers_example_3_2_constraint(theta: np.ndarray, xbar: float) -> None:
    paper = xbar * np.cos(theta.sum(-1)) - np.cos(theta[:, 1] + theta[:, 2]) - np.cos(theta[:, 2]) - 1.0
    ours = TipNormalThrough(np.array([xbar, 0.0])).value(Kinematics(UNIT3, theta))[:, 0]
    np.testing.assert_allclose(ours, paper, atol=1e-12)


def test_optimizing_link_line_distance_puts_the_point_on_the_tip_normal() -> None:
    # Example 3.2: where the criterion is extremal, (xbar, 0) lies on the line through the tip
    # perpendicular to link 3, i.e. TipNormalThrough holds. With the tip fixed, d = u3 x (p - tip)
    # depends on phi3 alone and dd/dphi3 = -G_tip, so N^T grad g = -2 d G_tip dphi3/ds vanishes
    # on three families: d = 0 (a minimum), G_tip = 0, and dphi3/ds = 0, which needs links 1 and
    # 2 in line (sin theta2 = 0): the paper's algorithmic singularities.
    xbar = np.array([2.5, 0.0])
    optimal = Optimal(LinkLineDistance(3, xbar))
    rng = np.random.default_rng(7)
    theta, error = project(UNIT3, optimal, np.array([1.6, 0.9]), rng.uniform(-3, 3, (300, 3)), 1e-12)
    kin = Kinematics(UNIT3, theta[error < 1e-11])
    d = LinkLineDistance(3, xbar).signed_distance(kin)
    on_optimum = kin.theta[(np.abs(d) > 1e-3) & (np.abs(np.sin(kin.theta[:, 1])) > 1e-3)]
    elsewhere = kin.theta[(np.abs(d) > 1e-3) & (np.abs(np.sin(kin.theta[:, 1])) <= 1e-3)]
    assert np.all(np.abs(np.sin(elsewhere[:, 1])) < 1e-9)
    assert len(on_optimum) > 10
    residual = TipNormalThrough(xbar).value(Kinematics(UNIT3, on_optimum))
    np.testing.assert_allclose(residual, 0.0, atol=1e-9)


def test_stack_concatenates_rows() -> None:
    chain = CHAINS[2]
    stack = Stack((JointEquality((2, 3)), TipNormalThrough(np.array([2.0, 0.0]))))
    kin = Kinematics(chain, np.array([0.1, 0.4, 0.2, -0.3]))
    assert stack.size(chain) == 2
    assert extended_jacobian(stack, kin).shape == (4, 4)


def test_extremum_tells_maximum_from_minimum() -> None:
    # On theta2 = theta3 near the straight arm sin^2 is a maximum at the elbow-bent optimum.
    theta = np.array([-0.766301, 1.01128, 1.01128])
    assert Optimal(Sin2()).extremum(Kinematics(UNIT3, theta)) == "maximum"
    assert Optimal(Sin2(), "minimize").extremum(Kinematics(UNIT3, theta)) == "maximum"


def test_optimal_held_rows_converge_to_central_differences_at_a_nearly_singular_reduced_chain() -> None:
    """Found by the property test below: joint 2 held at (0, 2.875, 1, 0) leaves the reduced chain
    nearly singular (sigma_min 3.2e-3); the analytic row is right, as differences converging like
    h^2 towards it show (h = 1e-4: 2.4e-3, 1e-5: 2.4e-5)."""
    from xjac.kinematics.nullspace import null_basis
    from xjac.redundancy.constraints import OptimalHeld

    chain, criterion, theta0, keep = CHAINS[2], Manipulability(), np.array([0.0, 2.875, 1.0, 0.0]), [0, 2, 3]
    W = null_basis(Kinematics(chain, theta0).J[:, keep])

    def frozen(t: np.ndarray) -> np.ndarray:
        k_t = Kinematics(chain, t)
        return W.T @ null_projector(k_t.J[:, keep]) @ criterion.gradient(k_t)[keep]

    analytic = OptimalHeld(criterion, "maximize", 2).jacobian(Kinematics(chain, theta0))
    errors = [float(np.max(np.abs(analytic - central_difference(frozen, theta0, h)))) for h in (1e-4, 1e-5)]
    assert errors[1] < 0.02 * errors[0] and errors[1] < 1e-4


@settings(max_examples=30, deadline=None)
@given(st.integers(2, len(CHAINS) - 1), st.data())
def test_optimal_held_rows_are_the_reduced_chains_frozen_frame_derivative(k: int, data: st.DataObject) -> None:
    # With joint j held, OptimalHeld is Optimal on the chain without joint j: its row is the
    # derivative of W^T P_r(theta) grad_r g with W = N_r(theta0) held fixed (exact for one row),
    # every column kept (theta_j moves the reduced Jacobian too).
    from xjac.kinematics.nullspace import null_basis
    from xjac.redundancy.constraints import OptimalHeld

    chain = CHAINS[k]
    criterion = Manipulability()
    joint = data.draw(st.integers(1, chain.n))
    keep = [i for i in range(chain.n) if i != joint - 1]
    held = OptimalHeld(criterion, "maximize", joint)
    assert held.size(chain) == chain.n - 3
    for theta0 in regular(chain, data.draw(configurations(chain.n, 3))):
        J0 = Kinematics(chain, theta0).J[:, keep]
        if np.linalg.svd(J0, compute_uv=False)[-1] < 1e-2:  # central differences at h = 1e-6 err
            continue  # like h^2 / sigma^3 there (found: sigma 3.2e-3 at (0, 2.875, 1, 0), joint 2: 2.2e-6)
        W = null_basis(J0)

        def frozen(t: np.ndarray) -> np.ndarray:
            k_t = Kinematics(chain, t)
            return W.T @ null_projector(k_t.J[:, keep]) @ criterion.gradient(k_t)[keep]

        kin = Kinematics(chain, theta0)
        np.testing.assert_allclose(held.jacobian(kin), central_difference(frozen, theta0), atol=1e-6)
        np.testing.assert_allclose(held.value(kin), frozen(theta0), atol=1e-12)
        if held.size(chain) == 1:  # one row: the exact derivative of G itself
            numeric = central_difference(lambda t: held.value(Kinematics(chain, t)), theta0)
            np.testing.assert_allclose(held.jacobian(kin), numeric, atol=1e-6)
