"""Criteria: the paper's formulas, and gradients and Hessians against central differences."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import CHAINS, UNIT3, central_difference, configurations
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import jacobian
from xjac.redundancy.criteria import JointCentering, LinkLineDistance, Manipulability, Sin2


def criteria_for(n: int) -> list:
    return [
        Sin2(),
        Manipulability(),
        LinkLineDistance(min(3, n), np.array([2.5, 0.3])),
        LinkLineDistance(1, np.array([-0.4, 1.1])),
        JointCentering(np.linspace(-0.5, 0.5, n), np.linspace(1.0, 2.0, n)),
    ]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, len(CHAINS) - 1), st.data())
def test_gradients_and_hessians_match_central_differences(k: int, data: st.DataObject) -> None:
    chain = CHAINS[k]
    theta = data.draw(configurations(chain.n, 3))
    for criterion in criteria_for(chain.n):
        grad = criterion.gradient(Kinematics(chain, theta))
        numeric = central_difference(lambda t: criterion.value(Kinematics(chain, t)), theta)
        np.testing.assert_allclose(grad, numeric, atol=2e-7, err_msg=type(criterion).__name__)
        hess = criterion.hessian(Kinematics(chain, theta))
        numeric = central_difference(lambda t: criterion.gradient(Kinematics(chain, t)), theta)
        np.testing.assert_allclose(hess, numeric, atol=2e-6, err_msg=type(criterion).__name__)


@settings(max_examples=50, deadline=None)
@given(configurations(3, 4), st.floats(1.0, 4.0))
def test_link_line_distance_is_the_papers_example_3_2_criterion(theta: np.ndarray, xbar: float) -> None:
    # g = (sin(theta1+theta2+theta3) xbar - r1 sin(theta2+theta3) - r2 sin theta3)^2, r = 1
    paper = (np.sin(theta.sum(-1)) * xbar - np.sin(theta[:, 1] + theta[:, 2]) - np.sin(theta[:, 2])) ** 2
    ours = LinkLineDistance(3, np.array([xbar, 0.0])).value(Kinematics(UNIT3, theta))
    np.testing.assert_allclose(ours, paper, atol=1e-12)


def test_manipulability_is_det_J_J_transpose() -> None:
    theta = np.random.default_rng(3).uniform(-3, 3, (6, 3))
    J = jacobian(UNIT3, theta)
    np.testing.assert_allclose(
        Manipulability().value(Kinematics(UNIT3, theta)),
        np.linalg.det(J @ np.swapaxes(J, -1, -2)),
        atol=1e-12,
    )


def test_sin2_skips_the_first_joint() -> None:
    theta = np.array([1.0, 0.5, -0.25])
    assert Sin2().value(Kinematics(UNIT3, theta)) == np.sin(0.5) ** 2 + np.sin(-0.25) ** 2
    assert Sin2().gradient(Kinematics(UNIT3, theta))[0] == 0.0
