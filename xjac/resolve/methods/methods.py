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

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import damped_solve, null_projector, pseudoinverse, robust_solve
from xjac.problem import Settings
from xjac.redundancy.constraints import Constraint, Optimal, extended_jacobian

Velocity = Callable[[Constraint, Settings, Kinematics, FloatArray], FloatArray]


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
