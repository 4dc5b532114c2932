"""Kinematic and algorithmic singularities: measures, Theorem 3.2, and the kind of a hit.

A configuration is a *kinematic* singularity when J loses rank (sigma_min(J) -> 0) and an
*algorithmic* one when J has full rank but J_e = [J; dG/dtheta] is singular (Definition 3.1).
Theorem 3.2: with J of full rank, J_e is singular exactly when (dG/dtheta) P has rank < n - m,
equivalently when B = (dG/dtheta) N is singular for a null basis N of J.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import determinant, sigma_min, sigma_min_J
from xjac.kinematics.model import ChainModel
from xjac.redundancy.constraints import Constraint, extended_jacobian
from xjac.redundancy.scale import cached_row_scale

Kind = Literal["kinematic", "algorithmic"]


def measures(constraint: Constraint, kin: Kinematics) -> dict[str, FloatArray]:
    """Units-free sigma_min(J), sigma_min(J_e) and det J_e at configurations kin.theta (..., n).

    Every row is divided by its scale (scale.py): sigma_min(J) / reach, and J_e with its tip rows
    divided by the reach and each constraint row by its gradient scale. These are the numbers the
    singularity threshold is compared with, on any length unit; det keeps its sign.
    """
    scale = cached_row_scale(kin.chain, constraint)
    J_e = extended_jacobian(constraint, kin) / scale[:, None]
    return {
        "sigma_min_J": sigma_min_J(J_e[..., : kin.chain.m, :]),
        "sigma_min_Je": sigma_min(J_e),
        "det_Je": determinant(J_e),
    }


#: (3.7) is solvable when A x' lies in the range of B to this relative residual
SMOOTH_RESIDUAL = 1e-6


def continuation_test(
    constraint: Constraint, kin: Kinematics, x_dot: FloatArray, threshold: float
) -> tuple[bool, float]:
    """Definition 3.1 at one algorithmic singular configuration kin.theta (1, n): can the path go on
    smoothly there? Differentiating G(theta) = 0 along J theta' = x' with theta' = J^+ x' + N v gives
    (3.7) 0 = A x' + B v, A = (dG/dtheta) J^+, B = (dG/dtheta) N (Theorem 3.2's matrix). It is solvable
    for the path's own x' when A x' lies in the range of B: its directions with singular values above
    `threshold` x |dG/dtheta| (the singular one is left out: at the hit it is zero). Returns
    (solvable, residual): the least-squares residual |A x' - B v*| relative to |dG/dtheta| |J^+| |x'|;
    solvable when it is at most SMOOTH_RESIDUAL (the tip crossing Example 3.1's base), else a fold."""
    D = constraint.jacobian(kin)[0]
    J, N = kin.J[0], kin.N[0]
    J_plus = np.linalg.pinv(J)
    A, B = D @ J_plus, D @ N
    r = A @ x_dot
    U, s, _ = np.linalg.svd(B)
    kept = U[:, : int(np.sum(s > threshold * max(float(np.linalg.norm(D)), 1e-300)))]  # |N| = 1: B's scale is |D|
    off = r - kept @ (kept.T @ r)
    scale = float(np.linalg.norm(D) * np.linalg.norm(J_plus) * np.linalg.norm(x_dot))
    residual = float(np.linalg.norm(off) / scale) if scale > 0 else 0.0
    return residual <= SMOOTH_RESIDUAL, residual


def reduced_constraint_matrix(constraint: Constraint, kin: Kinematics) -> FloatArray:
    """B = (dG/dtheta) N, the (n-m) x (n-m) matrix of Theorem 3.2 (eq. 3.6 with P -> N)."""
    return constraint.jacobian(kin) @ kin.N


def kind_of(sigma_min_J_value: float, threshold: float) -> Kind:
    """A hit is kinematic when J itself is (near) singular there, algorithmic otherwise."""
    return "kinematic" if sigma_min_J_value < threshold else "algorithmic"


#: sigma_min(J_e) (units-free) below this at every configuration tried: rank-deficient everywhere
DEGENERATE = 1e-10
DEGENERATE_SEEDS = 64


def everywhere_singular(
    constraint: Constraint, chain: ChainModel, limits: FloatArray | None
) -> tuple[float, bool] | None:
    """The largest units-free sigma_min(J_e) over DEGENERATE_SEEDS random configurations (inside the
    joint limits where they are finite, else in [-pi, pi]) when it stays below DEGENERATE there: a
    constraint that leaves J_e singular at every configuration (two identical equations, a criterion
    blind to some self-motion, a zero-weight sum) does not resolve the redundancy anywhere; with it,
    whether J itself is rank-deficient at every one of them too (the chain's fault: coincident or
    parallel joint axes give the tip fewer directions than the task has rows). None when some
    configuration is regular (the usual case)."""
    rng = np.random.default_rng(0)
    low, high = np.full(chain.n, -np.pi), np.full(chain.n, np.pi)
    if limits is not None:
        finite = np.all(np.isfinite(limits), axis=1)
        low, high = np.where(finite, limits[:, 0], low), np.where(finite, limits[:, 1], high)
    theta = rng.uniform(low, high, (DEGENERATE_SEEDS, chain.n))
    with np.errstate(all="ignore"):
        J_e = extended_jacobian(constraint, Kinematics(chain, theta))
        # one scale for every constraint row (their largest norm anywhere), not the per-row scales
        # of the planner: a row that is round-off everywhere must stay small, not be blown up to 1
        rows = np.sqrt(np.sum(J_e[..., chain.m :, :] ** 2, axis=-1))
        largest = float(np.max(np.where(np.isfinite(rows), rows, 0.0)))
        J_sigma = sigma_min_J(J_e[..., : chain.m, :] / chain.task_scale[:, None])
        chain_fault = bool(np.max(np.where(np.isfinite(J_sigma), J_sigma, 0.0)) < DEGENERATE)
        if not largest > 0:
            return 0.0, chain_fault
        scale = np.concatenate([chain.task_scale, np.full(J_e.shape[-2] - chain.m, largest)])
        values = sigma_min(J_e / scale[:, None])
    best = float(np.max(np.where(np.isfinite(values), values, 0.0)))
    return (best, chain_fault) if best < DEGENERATE else None
