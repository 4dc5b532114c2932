"""Resolution methods: joint velocities from tip velocities, one signature for all.

    extended_jacobian     theta' = J_e^-1 [x'; -k G]                     (eq. 3.4)
    pseudoinverse         theta' = J^+ x'                                (eq. 3.2)
    gradient_projection   theta' = J^+ x' + P v,  v = +-k grad g          (eq. 3.5)
    damped_least_squares  theta' = J^T (J J^T + lambda^2 I)^-1 x'

`x'` already carries the closed-loop tip term (x'_ref + k e) where the planner adds one.
All functions are batched over leading axes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from xjac.arrays import row_norms
from xjac.chain import FloatArray, Kinematics, determinant, null_projector, pseudoinverse
from xjac.constraints import Constraint, Optimal, extended_jacobian
from xjac.problem import Settings

Velocity = Callable[[Constraint, Settings, Kinematics, FloatArray], FloatArray]


def damped_solve(A: FloatArray, b: FloatArray, damping: float | FloatArray) -> FloatArray:
    """x = A^T (A A^T + damping^2 I)^-1 b for (..., m, n) A and (..., m) b; never singular."""
    m = A.shape[-2]
    damping = np.asarray(damping, dtype=float)
    gram = A @ np.swapaxes(A, -1, -2) + (damping**2)[..., None, None] * np.eye(m)
    return np.einsum("...km,...k->...m", A, np.linalg.solve(gram, b[..., None])[..., 0])


def robust_solve(A: FloatArray, b: FloatArray, floor: float = 1e-12) -> FloatArray:
    """Solve square systems A x = b (batched); near-singular ones by minimum-norm damping.

    Where |det A| is below `floor` times the product of the row norms the system is solved by
    damped least squares with damping `floor`, so an exactly singular A gives a finite answer.
    """
    if A.ndim == 2:
        return _robust_solve_one(A, b, floor)
    det = determinant(A)
    norms = row_norms(A)
    scale = norms[..., 0].copy()
    for k in range(1, norms.shape[-1]):
        scale *= norms[..., k]
    ill = ~(np.abs(det) > floor * np.maximum(scale, 1e-300))
    x = np.zeros(b.shape)
    good = ~ill
    if np.any(good):
        x[good] = np.linalg.solve(A[good], b[good][..., None])[..., 0]
    if np.any(ill):
        x[ill] = damped_solve(A[ill], b[ill], np.sqrt(floor))
    return x


def _robust_solve_one(A: FloatArray, b: FloatArray, floor: float) -> FloatArray:
    """robust_solve for a single system, without the batch machinery (it dominates there)."""
    scale = float(np.prod(np.sqrt((A * A).sum(axis=1))))
    if abs(float(np.linalg.det(A))) > floor * max(scale, 1e-300):
        return np.asarray(np.linalg.solve(A, b), dtype=float)
    gram = A @ A.T + floor * np.eye(A.shape[0])
    return np.asarray(A.T @ np.linalg.solve(gram, b), dtype=float)


def extended_jacobian_velocity(
    constraint: Constraint, settings: Settings, kin: Kinematics, x_dot: FloatArray
) -> FloatArray:
    """theta' = J_e^-1 [x'; -k G] (eq. 3.4 with a restoring term on the constraint)."""
    rhs = np.concatenate([x_dot, -settings.gain * constraint.value(kin)], axis=-1)
    return robust_solve(extended_jacobian(constraint, kin), rhs)


def pseudoinverse_velocity(
    constraint: Constraint, settings: Settings, kin: Kinematics, x_dot: FloatArray
) -> FloatArray:
    """theta' = J^+ x' (eq. 3.2): least joint speed; the constraint plays no part."""
    return np.einsum("...ka,...a->...k", pseudoinverse(kin.J), x_dot)


def gradient_projection_velocity(
    constraint: Constraint, settings: Settings, kin: Kinematics, x_dot: FloatArray
) -> FloatArray:
    """theta' = J^+ x' + P v with v = k grad g (maximize) or -k grad g (minimize) (eq. 3.5)."""
    J = kin.J
    base = np.einsum("...ka,...a->...k", pseudoinverse(J), x_dot)
    if not isinstance(constraint, Optimal):
        return base
    sign = 1.0 if constraint.goal == "maximize" else -1.0
    v = sign * settings.gain * constraint.criterion.gradient(kin)
    return base + np.einsum("...kl,...l->...k", null_projector(J), v)


def damped_least_squares_velocity(
    constraint: Constraint, settings: Settings, kin: Kinematics, x_dot: FloatArray
) -> FloatArray:
    """theta' = J^T (J J^T + lambda^2 I)^-1 x': bounded speed near kinematic singularities."""
    return damped_solve(kin.J, x_dot, settings.damping)


VELOCITIES: dict[str, Velocity] = {
    "extended_jacobian": extended_jacobian_velocity,
    "pseudoinverse": pseudoinverse_velocity,
    "gradient_projection": gradient_projection_velocity,
    "damped_least_squares": damped_least_squares_velocity,
}
