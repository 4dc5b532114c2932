"""Kinematics of the planar chain against brute force and central differences."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import CHAINS, UNIT3, central_difference, configurations
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import fk, hessian, jacobian, third_derivative
from xjac.kinematics.linalg import sigma_min_J, sigma_min_square
from xjac.kinematics.nullspace import null_basis

chain_index = st.integers(0, len(CHAINS) - 1)


def test_fk_of_the_three_bar_matches_the_paper() -> None:
    theta = np.array([0.3, -1.1, 0.7])
    a1, a2, a3 = np.cumsum(theta)
    expected = [np.cos(a1) + np.cos(a2) + np.cos(a3), np.sin(a1) + np.sin(a2) + np.sin(a3)]
    np.testing.assert_allclose(fk(UNIT3, theta), expected, atol=1e-15)


def test_batched_calls_equal_single_calls() -> None:
    theta = np.random.default_rng(1).uniform(-3, 3, (4, 5, 3))
    batched = jacobian(UNIT3, theta)
    assert batched.shape == (4, 5, 2, 3)
    np.testing.assert_allclose(batched[2, 3], jacobian(UNIT3, theta[2, 3]), atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(chain_index, st.data())
def test_jacobian_hessian_third_derivative_match_central_differences(k: int, data: st.DataObject) -> None:
    chain = CHAINS[k]
    theta = data.draw(configurations(chain.n, 3))
    np.testing.assert_allclose(jacobian(chain, theta), central_difference(lambda t: fk(chain, t), theta), atol=1e-7)
    np.testing.assert_allclose(
        hessian(chain, theta), central_difference(lambda t: jacobian(chain, t), theta), atol=1e-7
    )
    np.testing.assert_allclose(
        third_derivative(chain, theta), central_difference(lambda t: hessian(chain, t), theta), atol=1e-7
    )


@settings(max_examples=60, deadline=None)
@given(chain_index, st.data())
def test_null_basis_is_orthonormal_oriented_and_annihilated_by_J(k: int, data: st.DataObject) -> None:
    chain = CHAINS[k]
    theta = data.draw(configurations(chain.n, 2))
    J = jacobian(chain, theta)
    if np.min(sigma_min_J(J)) < 1e-6:
        return  # no (n-2)-dimensional null space to speak of at a kinematic singularity
    N = null_basis(J)
    assert N.shape == theta.shape + (chain.n - 2,)
    # round-off in N grows like eps * reach / sigma_min(J) near a singularity (so it differs between
    # numpy builds): the bound is that, not a fixed 1e-12
    bound = 100 * np.finfo(float).eps * chain.reach**2 / np.min(sigma_min_J(J))
    np.testing.assert_allclose(J @ N, 0.0, atol=max(1e-12, bound))
    np.testing.assert_allclose(
        np.swapaxes(N, -1, -2) @ N,
        np.broadcast_to(np.eye(chain.n - 2), (2, chain.n - 2, chain.n - 2)),
        atol=1e-12,
    )
    assert np.all(np.linalg.det(np.concatenate([np.swapaxes(J, -1, -2), N], axis=-1)) > 0)


def test_three_bar_null_basis_is_the_normalized_cross_product_of_the_rows_of_J() -> None:
    theta = np.array([0.4, 1.2, -0.5])
    J = jacobian(UNIT3, theta)
    cross = np.cross(J[0], J[1])
    np.testing.assert_allclose(null_basis(J)[:, 0], cross / np.linalg.norm(cross), atol=1e-15)


@settings(max_examples=80, deadline=None)
@given(configurations(3, 4))
def test_closed_form_sigma_min_matches_the_svd_even_at_singular_configurations(theta: np.ndarray) -> None:
    J = jacobian(UNIT3, theta)
    np.testing.assert_allclose(sigma_min_J(J), np.linalg.svd(J, compute_uv=False)[..., -1], atol=1e-7)
    A = np.concatenate([J, np.random.default_rng(0).normal(size=(4, 1, 3))], axis=-2)
    np.testing.assert_allclose(sigma_min_square(A), np.linalg.svd(A, compute_uv=False)[..., -1], rtol=1e-7, atol=1e-12)


def test_stretched_and_folded_arms_have_sigma_min_zero() -> None:
    for theta in ([0.3, 0.0, 0.0], [0.3, np.pi, 0.0], [0.3, np.pi, np.pi]):
        assert sigma_min_J(jacobian(UNIT3, np.array(theta))) < 1e-12


def test_kinematics_shares_one_evaluation() -> None:
    kin = Kinematics(UNIT3, np.array([0.1, 0.2, 0.3]))
    assert kin.J is kin.J
    np.testing.assert_allclose(kin.H, hessian(UNIT3, kin.theta))


@pytest.mark.parametrize("links", [[1.0], [1.0, -1.0], [1.0, np.nan], []])
def test_bad_links_are_refused(links: list[float]) -> None:
    from xjac.kinematics.chain import Chain

    with pytest.raises(ModelError):
        Chain(np.array(links))


def test_reach_and_core() -> None:
    from xjac.kinematics.chain import Chain

    assert UNIT3.reach == 3.0 and UNIT3.core == 0.0
    assert Chain(np.array([2.0, 0.5, 0.5])).core == pytest.approx(1.0)
