"""Two pieces of the compiled spatial kernel on their own, compiled, against LAPACK:
`_least_eigenvalue` (the certified least eigenvalue of a Gram matrix behind sigma_min(J) and
sigma_min(J_e)) and `_null_basis` (the oriented null basis of J by Householder QR, which replaced
the n cofactor determinants). Random matrices from hypothesis: spread, clustered and repeated
eigenvalues, rank-deficient Jacobians, warm and cold starts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import xjac
from tests.conftest import TASKS
from xjac.numerics import kernel, spatial_kernel
from xjac.numerics.backend import backend_for

pytestmark = pytest.mark.skipif(not kernel.available(), reason="numba (the fast extra) is not installed")
EPS = 2.220446049250313e-16


def _scratch(n: int, warm: np.ndarray | None) -> tuple[np.ndarray, ...]:
    v = np.full(n, np.nan)
    if warm is not None:
        v[: warm.size] = warm
    return (np.empty((n, n)), np.empty((n, n)), v, np.empty(n), np.empty(n, dtype=np.int64))


@st.composite
def grams(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray | None]:
    """A symmetric positive semidefinite s x s matrix (s <= 7) of a chosen spectrum, and maybe the
    least eigenvector of a nearby matrix (a warm start, as the previous sample gives one)."""
    s = draw(st.integers(1, 7))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    kind = draw(st.sampled_from(["spread", "cluster", "repeated", "decades", "rank_deficient"]))
    if kind == "spread":
        values = rng.uniform(0.0, 10.0, s)
    elif kind == "cluster":
        values = 2.0 + 1e-9 * rng.normal(size=s)
    elif kind == "repeated":
        values = np.sort(rng.uniform(1.0, 2.0, s))
        values[: min(2, s)] = values[0]
    elif kind == "decades":
        values = 10.0 ** rng.uniform(-12, 2, s)
    else:
        values = rng.uniform(0.5, 3.0, s)
        values[0] = 0.0
    Q = np.linalg.qr(rng.normal(size=(s, s)))[0]
    G = (Q * values) @ Q.T
    G = 0.5 * (G + G.T)
    warm = None
    if draw(st.booleans()):
        E = 1e-3 * rng.normal(size=(s, s))
        warm = np.linalg.eigh(G + E @ E.T)[1][:, 0]
    return G, warm


@settings(max_examples=300, deadline=None)
@given(grams(), st.integers(0, 1))
@example((np.zeros((1, 1)), np.ones(1)), 0)  # found by this test: a zero pivot of G - rho I with G = 0 divided by zero
def test_the_least_eigenvalue_is_lapacks_where_it_is_certified(
    case: tuple[np.ndarray, np.ndarray | None], pad: int
) -> None:
    spatial_kernel.load()
    G, warm = case
    s = G.shape[0]
    n = s + pad  # the scratch may be larger than the matrix (J's Gram in n-sized arrays)
    padded = np.zeros((n, n))
    padded[:s, :s] = G
    trace = float(np.trace(G))
    scratch = _scratch(n, warm)
    least = spatial_kernel._least_eigenvalue(padded, s, trace, scratch)
    reference = float(np.linalg.eigvalsh(G)[0])
    if least < 0:  # not certified: the caller asks LAPACK, and starts the next sample afresh
        assert least == -1.0 and math.isnan(scratch[2][0])
        return
    assert least >= 0.0 and math.isfinite(least)
    assert abs(least - max(reference, 0.0)) <= 8 * s * EPS * trace + 8 * EPS * trace, (least, reference)
    assert abs(np.linalg.norm(scratch[2][:s]) - 1.0) < 1e-12  # the vector kept for the next call


def test_along_a_plan_every_sample_is_certified_from_the_last() -> None:
    """On panda_pose's samples, in order, the warm start certifies every Gram matrix of J and J_e
    (LAPACK is the exception, not the rule) and agrees with LAPACK to eps |A|^2."""
    spatial_kernel.load()
    problem = xjac.load_task(TASKS / "panda_pose.yaml")
    run = xjac.plan(problem)
    compiled = backend_for(problem.chain, problem.constraint, "compiled", 1)
    targets = problem.path.reference(run.t)[0]
    n, m = problem.chain.n, problem.chain.m
    scratch_J, scratch_Je = _scratch(n, None), _scratch(n, None)
    uncertified = 0
    for k in range(0, len(run.t), 7):
        J_e = compiled.system(run.theta[k], targets[k])[1]
        for G, size, scratch in ((J_e[:m] @ J_e[:m].T, m, scratch_J), (J_e.T @ J_e, n, scratch_Je)):
            padded = np.zeros((n, n))
            padded[:size, :size] = G
            trace = float(np.trace(G))
            least = spatial_kernel._least_eigenvalue(padded, size, trace, scratch)
            if least < 0:
                uncertified += 1
                scratch[2][:size] = np.linalg.eigh(G)[1][:, 0]
                continue
            assert abs(least - np.linalg.eigvalsh(G)[0]) <= 16 * size * EPS * trace
    assert uncertified <= 2  # the first of each Gram matrix may be cold


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from([2, 3, 5, 6]),
    st.integers(1, 3),
    st.integers(0, 2**32 - 1),
    st.sampled_from(["random", "zero_column", "near", "aligned"]),
)
def test_the_null_basis_is_null_basis_and_the_cofactors_direction(m: int, r: int, seed: int, kind: str) -> None:
    """B is orthonormal, annihilated by J, det [J^T B] > 0, and numpy's null_basis (LAPACK's QR)
    column by column; with one spare freedom the normalized cofactors of a last row."""
    from xjac.kinematics.nullspace import null_basis

    spatial_kernel.load()
    rng = np.random.default_rng(seed)
    n = m + r
    J = rng.normal(size=(m, n))
    if kind == "zero_column":
        J[:, int(rng.integers(n))] = 0.0
    elif kind == "near":  # a first column almost in the others' span
        J[:, 0] = J[:, 1:] @ rng.normal(size=n - 1) + 1e-6 * rng.normal(size=m)
    elif kind == "aligned":  # a row of J^T already zero below its diagonal: LAPACK does not reflect it
        J[0, 1:] = 0.0
    B = np.empty((n, n))
    spatial_kernel._null_basis(J, m, n, np.empty((n, n)), np.empty(n), B)
    B = B[:, :r]
    singular = np.linalg.svd(J, compute_uv=False)
    condition = singular[0] / singular[-1]
    np.testing.assert_allclose(B.T @ B, np.eye(r), atol=1e-14 * n)
    assert np.max(np.abs(J @ B)) < 1e-13 * singular[0] * n
    assert np.linalg.det(np.hstack([J.T, B])) > 0
    np.testing.assert_allclose(B, null_basis(J), atol=1e-14 * condition * n)
    if r == 1:
        cofactors = np.array([(-1.0) ** (n - 1 + i) * np.linalg.det(np.delete(J, i, axis=1)) for i in range(n)])
        np.testing.assert_allclose(B[:, 0], cofactors / np.linalg.norm(cofactors), atol=1e-14 * condition * n)
