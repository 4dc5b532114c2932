"""A tip orientation task (m = 3): the task map, its derivatives, the null basis, Theorem 3.2."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import central_difference, configurations
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain, hessian, jacobian, task_error, task_value, third_derivative
from xjac.kinematics.linalg import sigma_min_J
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.criteria import JointCentering, Manipulability, ObstacleClearance

ORIENTED = [
    Chain(np.array([1.0, 0.8, 0.6, 0.4]), orientation=True),
    Chain(np.array([0.5, 1.2, 0.9, 0.7, 0.3]), orientation=True),
    Chain(np.array([0.3, 0.3, 0.3, 0.3, 0.3, 0.3]), orientation=True),
]


def test_the_task_is_the_tip_and_the_last_links_angle() -> None:
    chain = ORIENTED[0]
    theta = np.array([0.3, -0.2, 0.5, 0.1])
    tip = task_value(chain, theta)
    assert tip.shape == (3,) and tip[2] == pytest.approx(0.7)
    np.testing.assert_allclose(Kinematics(chain, theta).tip, tip)
    assert chain.m == 3 and chain.redundancy == 1
    J = jacobian(chain, theta)
    assert J.shape == (3, 4) and np.all(J[2] == 1.0)
    assert np.all(hessian(chain, theta)[2] == 0.0) and np.all(third_derivative(chain, theta)[2] == 0.0)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, len(ORIENTED) - 1), st.data())
def test_task_derivatives_match_central_differences(k: int, data: st.DataObject) -> None:
    chain = ORIENTED[k]
    theta = data.draw(configurations(chain.n, 2))
    kin = Kinematics(chain, theta)
    np.testing.assert_allclose(kin.J, central_difference(lambda t: task_value(chain, t), theta), atol=1e-7)
    np.testing.assert_allclose(kin.H, central_difference(lambda t: jacobian(chain, t), theta), atol=1e-7)
    np.testing.assert_allclose(kin.T, central_difference(lambda t: hessian(chain, t), theta), atol=1e-7)
    np.testing.assert_array_equal(Kinematics(chain, theta).Tp, kin.T[..., :2, :, :, :])  # made alone: position rows


@settings(max_examples=60, deadline=None)
@given(st.integers(0, len(ORIENTED) - 1), st.data())
def test_the_null_basis_of_the_task_jacobian(k: int, data: st.DataObject) -> None:
    chain = ORIENTED[k]
    theta = data.draw(configurations(chain.n, 3))
    kin = Kinematics(chain, theta)
    N = kin.N
    assert N.shape == (3, chain.n, chain.n - 3)
    full = sigma_min_J(kin.J) > 1e-6
    np.testing.assert_allclose((kin.J @ N)[full], 0.0, atol=1e-12)
    np.testing.assert_allclose(
        (np.swapaxes(N, -1, -2) @ N)[full],
        np.broadcast_to(np.eye(chain.n - 3), N[full].shape[:1] + (chain.n - 3,) * 2),
        atol=1e-12,
    )
    frame = np.concatenate([np.swapaxes(kin.J, -1, -2), N], axis=-1)
    assert np.all(np.linalg.det(frame[full]) > 0)  # oriented: det [J^T N] > 0


@settings(max_examples=60, deadline=None)
@given(configurations(4, 2))
@example(  # found by a run: sigma_min(J) = 1.4e-3, manipulability's row 4.6e-5 from the differences,
    # all of it the ridge of (J J^T + ridge)^-1 (its error grows as 1 / sigma^2: 7e-8 at sigma 0.037,
    # 7e-6 at 0.0037), not the formula
    np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.00390625, 0.0]).reshape(2, 4),
)
def test_the_optimality_row_is_the_derivative_of_G_with_one_degree_of_redundancy(theta: np.ndarray) -> None:
    """For n - m = 1, N is a unit vector (N^T dN = 0), so dG/dtheta is G's exact derivative, up to
    the ridge 1e-12 trace(J J^T) that keeps the Lagrange multipliers finite at a singularity: it
    moves them by ridge / sigma^2 relative, allowed here with a margin of 100."""
    chain = ORIENTED[0]
    kin = Kinematics(chain, theta)
    sigma = sigma_min_J(kin.J)
    if np.any(sigma < 1e-3):
        return
    ridge = 1e-12 * np.trace(kin.J @ np.swapaxes(kin.J, -1, -2), axis1=-2, axis2=-1)
    allowed = (1e-6 + 100.0 * ridge / sigma**2)[:, None, None]
    obstacle = ObstacleClearance.of_point(np.array([1.0, 1.0]), (2, 3, 4))
    for criterion in (JointCentering(np.array([0.1, 0.2, -0.3, 0.4]), np.ones(4)), Manipulability(), obstacle):
        constraint = Optimal(criterion)
        numeric = central_difference(lambda t: constraint.value(Kinematics(chain, t)), theta)
        analytic = constraint.jacobian(kin)
        assert np.all(np.abs(analytic - numeric) <= allowed + 1e-5 * np.abs(numeric)), type(criterion).__name__


def test_task_error_counts_an_angle_by_the_arc_of_the_reach() -> None:
    chain = ORIENTED[0]
    error = task_error(chain, np.array([1.0, 2.0, 0.1]), np.array([1.0, 2.0, 0.0]))
    assert error == pytest.approx(0.1 * chain.reach)
    flat = Chain(np.array([1.0, 1.0, 1.0]))
    assert task_error(flat, np.array([3.0, 4.0]), np.zeros(2)) == pytest.approx(5.0)


def test_an_orientation_needs_three_links() -> None:
    with pytest.raises(ModelError, match="at least three links"):
        Chain(np.array([1.0, 1.0]), orientation=True)
