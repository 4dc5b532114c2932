"""Criteria: the paper's formulas, and gradients and Hessians against central differences."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import CHAINS, UNIT3, assert_criterion_derivatives, configurations
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import jacobian
from xjac.redundancy.criteria import (
    JointCentering,
    JointLimitMargin,
    LinkLineDistance,
    Manipulability,
    Sin2,
    WeightedSum,
)


def criteria_for(n: int) -> list:
    return [
        Sin2(),
        Manipulability(),
        LinkLineDistance(min(3, n), np.array([2.5, 0.3])),
        LinkLineDistance(1, np.array([-0.4, 1.1])),
        JointCentering(np.linspace(-0.5, 0.5, n), np.linspace(1.0, 2.0, n)),
        WeightedSum(((1.0, Sin2()), (-0.3, Manipulability()), (0.2, LinkLineDistance(1, np.array([0.5, 0.5]))))),
    ]


WIDE = JointLimitMargin(np.full(8, -4.0), np.full(8, 4.0))  # every drawn configuration lies inside


@settings(max_examples=60, deadline=None)
@given(st.integers(0, len(CHAINS) - 1), st.data())
def test_joint_limit_margin_derivatives_inside_the_limits(k: int, data: st.DataObject) -> None:
    chain = CHAINS[k]
    margin = JointLimitMargin(WIDE.low[: chain.n], WIDE.high[: chain.n])
    theta = data.draw(configurations(chain.n, 3))
    assert_criterion_derivatives(margin, chain, theta, 1e-6, 1e-7, 1e-6)


def test_joint_limit_margin_is_zero_mid_range_and_finite_outside_the_limits() -> None:
    margin = JointLimitMargin(np.array([-1.0, 0.0, -2.0]), np.array([1.0, 2.0, 0.0]))
    middle = Kinematics(UNIT3, np.array([0.0, 1.0, -1.0]))
    assert abs(float(margin.value(middle))) < 1e-15 and np.allclose(margin.gradient(middle), 0.0)
    outside = Kinematics(UNIT3, np.array([[1.5, 1.0, -1.0], [0.0, -0.5, 0.3]]))
    for values in (margin.value(outside), margin.gradient(outside), margin.hessian(outside)):
        assert np.all(np.isfinite(values))
    assert margin.gradient(outside)[0, 0] > 0 and margin.gradient(outside)[1, 1] < 0  # descent points back inside


@settings(max_examples=40, deadline=None)
@given(st.integers(0, len(CHAINS) - 1), st.data())
def test_gradients_and_hessians_match_central_differences(k: int, data: st.DataObject) -> None:
    chain = CHAINS[k]
    theta = data.draw(configurations(chain.n, 3))
    for criterion in criteria_for(chain.n):
        assert_criterion_derivatives(criterion, chain, theta, 1e-7, 2e-7, 2e-6)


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
