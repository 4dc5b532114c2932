"""Kinematic and algorithmic singularities: measures, Theorem 3.2, and the kind of a hit.

A configuration is a *kinematic* singularity when J loses rank (sigma_min(J) -> 0) and an
*algorithmic* one when J has full rank but J_e = [J; dG/dtheta] is singular (Definition 3.1).
Theorem 3.2: with J of full rank, J_e is singular exactly when (dG/dtheta) P has rank < n - m,
equivalently when B = (dG/dtheta) N is singular for a null basis N of J.
"""

from __future__ import annotations

from typing import Literal

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import determinant, sigma_min, sigma_min_J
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


def reduced_constraint_matrix(constraint: Constraint, kin: Kinematics) -> FloatArray:
    """B = (dG/dtheta) N, the (n-m) x (n-m) matrix of Theorem 3.2 (eq. 3.6 with P -> N)."""
    return constraint.jacobian(kin) @ kin.N


def kind_of(sigma_min_J_value: float, threshold: float) -> Kind:
    """A hit is kinematic when J itself is (near) singular there, algorithmic otherwise."""
    return "kinematic" if sigma_min_J_value < threshold else "algorithmic"
