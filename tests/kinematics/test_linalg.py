"""linalg.py: the closed forms agree with LAPACK, and nothing blows up at singular matrices."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from xjac.kinematics.linalg import determinant, robust_solve, sigma_min, sigma_min_J, sigma_min_square

# LAPACK itself warns on subnormal matrices (np.linalg.det: "divide by zero"), so the comparison
# draws normal numbers; xjac's own functions on subnormal ones are a regression test below
entries = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False, allow_subnormal=False)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (8, 3, 3), elements=entries))
def test_closed_form_det_and_sigma_min_match_lapack(A: np.ndarray) -> None:
    assert np.allclose(determinant(A), np.linalg.det(A), atol=1e-12)
    svd = np.linalg.svd(A, compute_uv=False)
    # the documented accuracy: 1e-4 relative, plus round-off of the largest singular value
    for closed in (sigma_min_square(A), sigma_min(A)):
        assert np.all(np.abs(closed - svd[..., -1]) <= 1e-4 * svd[..., -1] + 1e-12 * (1 + svd[..., 0]))


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (8, 2, 5), elements=entries))
def test_sigma_min_of_a_wide_jacobian_matches_lapack(J: np.ndarray) -> None:
    expected = np.linalg.svd(J, compute_uv=False)[..., -1]
    assert np.allclose(sigma_min_J(J), expected, atol=1e-7 * (1 + np.abs(J).max()))


def test_robust_solve_is_finite_at_exactly_singular_systems() -> None:
    A = np.array([[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]], [[2.0, 0, 0], [0, 3.0, 0], [0, 0, 4.0]]])
    b = np.array([[1.0, 2.0, 1.0], [2.0, 3.0, 4.0]])
    x = robust_solve(A, b)
    assert np.all(np.isfinite(x))
    assert np.allclose(x[1], [1.0, 1.0, 1.0])  # a regular system is solved exactly
    assert np.allclose(A[0] @ x[0], b[0], atol=1e-5)  # a consistent singular one by its min-norm answer
    zero = robust_solve(np.zeros((3, 3)), np.ones(3))
    assert np.all(np.isfinite(zero))


def test_regression_sigma_min_of_a_rank_one_matrix_is_zero_not_round_off() -> None:
    # found by hypothesis: every entry 6.027e-05; the closed form gave 1e-5 instead of 0
    A = np.full((1, 3, 3), 6.02701186e-05)
    assert sigma_min_square(A)[0] < 1e-18


def test_regression_subnormal_matrices_give_finite_measures_without_warnings() -> None:
    # found by hypothesis: entries 2.2e-313 (subnormal); LAPACK's det warned there, ours must not
    A = np.full((2, 3, 3), 2.22507386e-313)
    A[0, 0, 0] = 0.0
    assert np.all(np.isfinite(determinant(A))) and np.all(np.isfinite(sigma_min_square(A)))
    assert np.all(sigma_min_square(A) < 1e-300)


def test_damped_solve_never_raises_when_the_damping_is_lost_in_round_off() -> None:
    """A rank-one A with a damping of 1e-9: A A^T + 1e-18 I is exactly singular in floating point
    (found by the kernel's random-plan test at a start with every link in line)."""
    from xjac.kinematics.linalg import damped_solve

    A = np.array([[1.0, 0.5, 0.25], [2.0, 1.0, 0.5]])
    b = np.array([1.0, 2.0])  # consistent: x = A^T (A A^T)^+ b solves it exactly
    with np.errstate(all="raise"):
        x = damped_solve(A, b, 1e-9)
    assert np.all(np.isfinite(x))
    np.testing.assert_allclose(A @ x, b, atol=1e-6)
    batch = damped_solve(np.stack([A, np.eye(2, 3)]), np.stack([b, b]), 1e-9)
    np.testing.assert_allclose(batch[1], [1.0, 2.0, 0.0], atol=1e-12)
