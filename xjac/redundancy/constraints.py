"""Constraints G(theta) = 0 that resolve the redundancy: value and row dG/dtheta, batched.

A constraint has `size(chain)` components; appended to the m x n task Jacobian (m = 2, or 3 with
orientation) its rows make the extended Jacobian J_e = [J; dG/dtheta] (eq. 3.4), square when the
components number n - m.
Every method takes a Kinematics (chain.py), so one evaluation shares J and its derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from xjac.arrays import FloatArray, axis_sum
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import ChainModel
from xjac.kinematics.nullspace import null_basis
from xjac.redundancy.criteria import Criterion

Goal = Literal["maximize", "minimize"]


class Constraint(Protocol):
    """What the planner needs of a constraint."""

    def size(self, chain: ChainModel) -> int: ...

    def value(self, kin: Kinematics) -> FloatArray: ...

    def jacobian(self, kin: Kinematics) -> FloatArray: ...


def residual(constraint: Constraint, kin: Kinematics) -> FloatArray:
    """|G(theta)|, the Euclidean norm over the constraint's components, shape (...,)."""
    return np.linalg.norm(constraint.value(kin), axis=-1)


def extended_jacobian(constraint: Constraint, kin: Kinematics) -> FloatArray:
    """J_e = [J; dG/dtheta] (eq. 3.4), shape (..., m + size, n)."""
    return np.concatenate([kin.J, constraint.jacobian(kin)], axis=-2)


#: Up to this many links, elementwise products and short-axis sums beat batched matmul (measured on
#: the bench: 3 links, 10,000 samples); beyond it, the (..., n, n-2, n) products grow like n^3.
SMALL = 4


@dataclass(frozen=True)
class Optimal:
    """G = N^T grad g = 0: no self-motion improves the criterion (Theorem 3.1, eq. 3.3).

    N is the oriented orthonormal null basis of J (Kinematics.N). With the Lagrange
    multipliers q = (J J^T)^-1 J grad g, the row is

        dG/dtheta = N^T (Hess g - sum_b q_b Hess f_b),

    the reduced Hessian of the Lagrangian g - q . f. For n = 3 it is the exact derivative of
    G (N is a unit vector, so N^T dN = 0); for n > 3 it is the derivative of W^T P(theta) grad g
    with the frame W = N(theta) held fixed, a function with the same zero set. Restricted to the
    null space, (dG/dtheta) N is the second derivative of g along the unit self-motions:
    negative definite at a maximum, positive definite at a minimum.
    """

    criterion: Criterion
    goal: Goal = "maximize"

    def size(self, chain: ChainModel) -> int:
        return chain.redundancy

    def value(self, kin: Kinematics) -> FloatArray:
        grad = self.criterion.gradient(kin)
        if kin.chain.n <= SMALL:
            return axis_sum(kin.N * grad[..., :, None], -2)
        return (grad[..., None, :] @ kin.N)[..., 0, :]

    def jacobian(self, kin: Kinematics) -> FloatArray:
        # Elementwise products and sums instead of einsum: much faster on many tiny matrices.
        J_grad = axis_sum(kin.J * self.criterion.gradient(kin)[..., None, :])  # (..., m)
        q = axis_sum(kin.JJt_inverse * J_grad[..., None, :])  # (..., m)
        H = kin.H
        lagrangian = self.criterion.hessian(kin)
        for a in range(kin.chain.m):
            lagrangian = lagrangian - q[..., a, None, None] * H[..., a, :, :]
        if kin.chain.n <= SMALL:
            return axis_sum(kin.N[..., :, :, None] * lagrangian[..., :, None, :], -3)
        return np.swapaxes(kin.N, -1, -2) @ lagrangian  # (..., n-2, n): matmul wins beyond SMALL links

    def self_motion_curvature(self, kin: Kinematics) -> FloatArray:
        """Second derivative of g along the unit self-motions, shape (..., n-2, n-2)."""
        return self.jacobian(kin) @ kin.N

    def extrema(self, kin: Kinematics) -> list[str]:
        """'maximum', 'minimum' or 'saddle' of g along the self-motion at each configuration (k, n)."""
        curvature = self.self_motion_curvature(kin)
        eig = np.linalg.eigvalsh(0.5 * (curvature + np.swapaxes(curvature, -1, -2)))
        maximum, minimum = np.all(eig < 0, axis=-1), np.all(eig > 0, axis=-1)
        return ["maximum" if hi else "minimum" if lo else "saddle" for hi, lo in zip(maximum, minimum, strict=True)]

    def extremum(self, kin: Kinematics) -> str:
        """'maximum', 'minimum' or 'saddle' of g along the self-motion at one configuration."""
        return self.extrema(Kinematics(kin.chain, kin.theta.reshape(1, -1)))[0]


@dataclass(frozen=True)
class OptimalHeld:
    """G = N_r^T grad_r g = 0: Optimal over the other joints while joint k is held (k 1-based).

    With joint k held (settings.on_joint_limit: hold, resolve/switching/hold.py) the self-motions left are
    those of the chain without joint k: N_r is the oriented null basis of J with column k removed
    and grad_r g the gradient without its k-th entry, so the row count is one less than the
    chain's redundancy. Its row is N_r^T (Hess g - sum_b q_b Hess f_b) with the Hessians' row k
    removed (every column kept: theta_k moves J_r too), q = (J_r J_r^T)^-1 J_r grad_r g: Optimal's
    formula on the reduced chain, exact where N_r is one vector, else with N_r's frame held fixed.
    Stacked under JointHeld(k, value) it makes a square system with the chain's redundancy.
    """

    criterion: Criterion
    goal: Goal
    joint: int

    def size(self, chain: ChainModel) -> int:
        if not 1 <= self.joint <= chain.n:
            raise ModelError(f"hold: joint {self.joint} outside 1..{chain.n}")
        return chain.redundancy - 1

    def _keep(self, kin: Kinematics) -> list[int]:
        return [k for k in range(kin.chain.n) if k != self.joint - 1]

    def _reduced(self, kin: Kinematics) -> tuple[FloatArray, FloatArray]:
        keep = self._keep(kin)
        J = kin.J[..., :, keep]
        return J, null_basis(J)

    def value(self, kin: Kinematics) -> FloatArray:
        _, N = self._reduced(kin)
        grad = self.criterion.gradient(kin)[..., self._keep(kin)]
        return (grad[..., None, :] @ N)[..., 0, :]

    def jacobian(self, kin: Kinematics) -> FloatArray:
        keep = self._keep(kin)
        J, N = self._reduced(kin)
        grad = self.criterion.gradient(kin)
        q = np.linalg.solve(J @ np.swapaxes(J, -1, -2), (J @ grad[..., keep, None]))[..., 0]  # (..., m)
        lagrangian = self.criterion.hessian(kin)
        H = kin.H
        for a in range(kin.chain.m):
            lagrangian = lagrangian - q[..., a, None, None] * H[..., a, :, :]
        return np.swapaxes(N, -1, -2) @ lagrangian[..., keep, :]


@dataclass(frozen=True)
class JointEquality:
    """G = theta_i - theta_j (Example 3.1 with unit links: theta_2 = theta_3). Joints 1-based."""

    joints: tuple[int, int]

    def __post_init__(self) -> None:
        i, j = self.joints
        if i == j:
            raise ModelError(f"joint_equality.joints: a joint cannot equal itself ({i}, {j})")
        if min(i, j) < 1:
            raise ModelError(f"joint_equality.joints: joints are numbered from 1, got {i}, {j}")

    def size(self, chain: ChainModel) -> int:
        if max(self.joints) > chain.n:
            raise ModelError(f"joint_equality.joints: {list(self.joints)} outside 1..{chain.n}")
        return 1

    def value(self, kin: Kinematics) -> FloatArray:
        i, j = self.joints
        return (kin.theta[..., i - 1] - kin.theta[..., j - 1])[..., None]

    def jacobian(self, kin: Kinematics) -> FloatArray:
        i, j = self.joints
        row = np.zeros(kin.chain.n)
        row[i - 1], row[j - 1] = 1.0, -1.0
        return np.broadcast_to(row, kin.theta.shape[:-1] + (1, kin.chain.n)).copy()


@dataclass(frozen=True)
class JointHeld:
    """G = theta_k - value: joint k held at `value` (a locked joint, or a wrist kept at an angle)
    while the others resolve the rest of the redundancy. Joint 1-based."""

    joint: int
    held: float

    def __post_init__(self) -> None:
        if self.joint < 1:
            raise ModelError(f"joint_held.joint: joints are numbered from 1, got {self.joint}")

    def size(self, chain: ChainModel) -> int:
        if self.joint > chain.n:
            raise ModelError(f"joint_held.joint: {self.joint} outside 1..{chain.n}")
        return 1

    def value(self, kin: Kinematics) -> FloatArray:
        return (kin.theta[..., self.joint - 1] - self.held)[..., None]

    def jacobian(self, kin: Kinematics) -> FloatArray:
        row = np.zeros(kin.chain.n)
        row[self.joint - 1] = 1.0
        return np.broadcast_to(row, kin.theta.shape[:-1] + (1, kin.chain.n)).copy()


@dataclass(frozen=True, eq=False)
class TipNormalThrough:
    """G = (p - tip) . u_n: the point p lies on the line through the tip normal to link n.

    Example 3.2's constraint for p = (xbar, 0):
    xbar cos(theta1+theta2+theta3) - r1 cos(theta2+theta3) - r2 cos theta3 - r3.
    Its row is dG/dtheta_l = u_n x (p - p_{l-1}).
    """

    point: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", np.asarray(self.point, dtype=float).reshape(2))

    def size(self, chain: ChainModel) -> int:
        return 1

    def _u(self, kin: Kinematics) -> FloatArray:
        return (kin.positions[..., -1, :] - kin.positions[..., -2, :]) / kin.chain.link_lengths[-1]

    def value(self, kin: Kinematics) -> FloatArray:
        return np.einsum("...a,...a->...", self.point - kin.position, self._u(kin))[..., None]

    def jacobian(self, kin: Kinematics) -> FloatArray:
        u = self._u(kin)[..., None, :]
        offsets = self.point - kin.positions[..., :-1, :]
        row = u[..., 0] * offsets[..., 1] - u[..., 1] * offsets[..., 0]
        return row[..., None, :]


@dataclass(frozen=True)
class Stack:
    """Several constraints at once, their components one after another (for n - 2 > 1)."""

    parts: tuple[Constraint, ...]

    def size(self, chain: ChainModel) -> int:
        return sum(part.size(chain) for part in self.parts)

    def value(self, kin: Kinematics) -> FloatArray:
        return np.concatenate([part.value(kin) for part in self.parts], axis=-1)

    def jacobian(self, kin: Kinematics) -> FloatArray:
        return np.concatenate([part.jacobian(kin) for part in self.parts], axis=-2)
