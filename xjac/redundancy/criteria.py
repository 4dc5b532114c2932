"""Criteria g(theta) to optimize along the self-motion: value, gradient and Hessian, batched.

Every criterion maps theta (..., n) to g (...,), grad g (..., n) and the Hessian (..., n, n);
`optimal` in constraints.py turns any of them into G = N^T grad g (Theorem 3.1), whose row
dG/dtheta needs the Hessian. Each class's docstring gives its formula and the derivation of its
derivatives (ObstacleClearance: the criterion for obstacles of every class); tests check every
gradient and Hessian against central differences.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import position_derivatives
from xjac.kinematics.linalg import jjt


class Criterion(Protocol):
    """What the planner needs of a criterion."""

    def value(self, kin: Kinematics) -> FloatArray: ...

    def gradient(self, kin: Kinematics) -> FloatArray: ...

    def hessian(self, kin: Kinematics) -> FloatArray: ...


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


@dataclass(frozen=True)
class Sin2:
    """g = sum_{i >= 2} sin^2 theta_i: for the three-bar, the paper's stand-in for manipulability."""

    def value(self, kin: Kinematics) -> FloatArray:
        return np.sum(np.sin(kin.theta[..., 1:]) ** 2, axis=-1)

    def gradient(self, kin: Kinematics) -> FloatArray:
        grad = np.sin(2.0 * kin.theta)
        grad[..., 0] = 0.0
        return grad

    def hessian(self, kin: Kinematics) -> FloatArray:
        n = kin.chain.n
        hess = np.zeros(kin.theta.shape + (n,))
        for i in range(1, n):
            hess[..., i, i] = 2.0 * np.cos(2.0 * kin.theta[..., i])
        return hess


@dataclass(frozen=True)
class Manipulability:
    """g = det(J J^T), Yoshikawa's manipulability index as Example 3.1 defines it.

    With M = J J^T and dM_l = dJ_l J^T + J dJ_l^T, g = M00 M11 - M01^2 differentiates by the
    product rule; the Hessian uses the chain's third derivatives.
    """

    def value(self, kin: Kinematics) -> FloatArray:
        return np.linalg.det(jjt(kin.J))

    def _dM(self, J: FloatArray, dJ: FloatArray) -> FloatArray:
        # dJ: (..., 2, n, L) -> dM: (..., 2, 2, L)
        return np.einsum("...akl,...bk->...abl", dJ, J) + np.einsum("...ak,...bkl->...abl", J, dJ)

    def gradient(self, kin: Kinematics) -> FloatArray:
        J, dJ = kin.J, kin.H
        M, dM = jjt(J), self._dM(J, dJ)
        return (
            dM[..., 0, 0, :] * M[..., 1, 1, None]
            + M[..., 0, 0, None] * dM[..., 1, 1, :]
            - 2.0 * M[..., 0, 1, None] * dM[..., 0, 1, :]
        )

    def hessian(self, kin: Kinematics) -> FloatArray:
        J, dJ, ddJ = kin.J, kin.H, kin.T
        M, dM = jjt(J), self._dM(J, dJ)
        ddM = (
            np.einsum("...aklq,...bk->...ablq", ddJ, J)
            + np.einsum("...akl,...bkq->...ablq", dJ, dJ)
            + np.einsum("...akq,...bkl->...ablq", dJ, dJ)
            + np.einsum("...ak,...bklq->...ablq", J, ddJ)
        )

        def outer(a: FloatArray, b: FloatArray) -> FloatArray:
            return a[..., :, None] * b[..., None, :]

        return (
            ddM[..., 0, 0, :, :] * M[..., 1, 1, None, None]
            + outer(dM[..., 0, 0, :], dM[..., 1, 1, :])
            + outer(dM[..., 1, 1, :], dM[..., 0, 0, :])
            + M[..., 0, 0, None, None] * ddM[..., 1, 1, :, :]
            - 2.0 * outer(dM[..., 0, 1, :], dM[..., 0, 1, :])
            - 2.0 * M[..., 0, 1, None, None] * ddM[..., 0, 1, :, :]
        )


@dataclass(frozen=True, eq=False)
class LinkLineDistance:
    """Squared distance from `point` to the line through link `link` (Example 3.2).

    With u = (cos phi_k, sin phi_k) and the signed distance d = u x (p - p_{k-1}):
        d d / d theta_l       = -u . (p - p_{l-1})                  for l <= k, else 0
        d2 d / d theta_l d_s  = -u x (p - p_{min(l,s)-1})            for l, s <= k, else 0
    and g = d^2, grad g = 2 d grad d, Hess g = 2 (grad d grad d^T + d Hess d).
    For k = 3 and p = (xbar, 0) this is the paper's
    (sin(theta1+theta2+theta3) xbar - r1 sin(theta2+theta3) - r2 sin theta3)^2.
    """

    link: int  # 1-based
    point: FloatArray  # (2,)

    def __post_init__(self) -> None:
        if self.link < 1:
            raise ModelError(f"link_line_distance.link: must be >= 1, got {self.link}")
        object.__setattr__(self, "point", np.asarray(self.point, dtype=float).reshape(2))

    def _parts(self, kin: Kinematics) -> tuple[FloatArray, FloatArray, FloatArray]:
        if self.link > kin.chain.n:
            raise ModelError(f"link_line_distance.link: {self.link} is not a link of {kin.chain.n}")
        k = self.link
        p = kin.positions
        u = (p[..., k, :] - p[..., k - 1, :]) / kin.chain.links[k - 1]
        offsets = self.point - p[..., :k, :]  # p - p_{l-1}, l = 1..k: (..., k, 2)
        return u, offsets, _cross(u, offsets[..., k - 1, :])

    def signed_distance(self, kin: Kinematics) -> FloatArray:
        """d = u x (p - p_{k-1}), positive when the point lies to the left of the link."""
        return self._parts(kin)[2]

    def value(self, kin: Kinematics) -> FloatArray:
        return self.signed_distance(kin) ** 2

    def _grad_d(self, kin: Kinematics) -> tuple[FloatArray, FloatArray]:
        u, offsets, d = self._parts(kin)
        grad = np.zeros(kin.theta.shape)
        grad[..., : self.link] = -np.einsum("...a,...la->...l", u, offsets)
        return grad, d

    def gradient(self, kin: Kinematics) -> FloatArray:
        grad_d, d = self._grad_d(kin)
        return 2.0 * d[..., None] * grad_d

    def hessian(self, kin: Kinematics) -> FloatArray:
        u, offsets, d = self._parts(kin)
        grad_d, _ = self._grad_d(kin)
        k = self.link
        lows = np.minimum.outer(np.arange(k), np.arange(k))
        hess_d = np.zeros(kin.theta.shape + (kin.chain.n,))
        hess_d[..., :k, :k] = -_cross(u[..., None, None, :], offsets[..., lows, :])
        return 2.0 * (grad_d[..., :, None] * grad_d[..., None, :] + d[..., None, None] * hess_d)


@dataclass(frozen=True, eq=False)
class JointCentering:
    """g = sum_i ((theta_i - c_i) / w_i)^2: distance from the middle of the joint ranges.

    `center` and `width` are per joint (defaults: 0 and 1, or the midpoint and half-range of
    the joint limits when the task gives them). Minimize it to keep joints centred.
    """

    center: FloatArray
    width: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", np.asarray(self.center, dtype=float))
        object.__setattr__(self, "width", np.asarray(self.width, dtype=float))
        if np.any(self.width <= 0):
            raise ModelError("joint_centering.width: every width must be > 0")

    def value(self, kin: Kinematics) -> FloatArray:
        return np.sum(((kin.theta - self.center) / self.width) ** 2, axis=-1)

    def gradient(self, kin: Kinematics) -> FloatArray:
        return 2.0 * (kin.theta - self.center) / self.width**2

    def hessian(self, kin: Kinematics) -> FloatArray:
        diag = np.broadcast_to(2.0 / self.width**2, kin.theta.shape)
        return diag[..., :, None] * np.eye(kin.chain.n)


@dataclass(frozen=True, eq=False)
class ObstacleClearance:
    """Keep links away from a disk: g = sum over links k, nodes j of w_j log |q_kj - c|^2.

    q_kj = (1 - s_j) p_{k-1} + s_j p_k are Gauss-Legendre nodes s_j on each link in `links`
    (1-based; the links the disk can impede), w_j their weights on [0, 1]. The sum is a quadrature
    of the mean log squared distance from the disk's centre c to the link: it falls to -infinity
    as a link approaches c, so maximizing it pushes every impeded link away, whatever the class
    of the obstacle. It is C-infinity wherever no node sits on c (the distance is floored there).
    With rho = |q - c|^2, grad rho = 2 (q - c)^T dq/dtheta and
    Hess rho = 2 (dq/dtheta)^T dq/dtheta + 2 sum_a (q - c)_a d2q_a/dtheta2, so
        grad g = sum w grad rho / rho,
        Hess g = sum w (Hess rho / rho - grad rho grad rho^T / rho^2).
    """

    center: FloatArray
    radius: float
    links: tuple[int, ...]
    nodes: int = 6

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", np.asarray(self.center, dtype=float).reshape(2))
        if not self.links or min(self.links) < 1:
            raise ModelError(f"obstacle_clearance.links: links are numbered from 1, got {list(self.links)}")

    def _nodes(self) -> tuple[FloatArray, FloatArray]:
        s, w = np.polynomial.legendre.leggauss(self.nodes)
        return 0.5 * (s + 1.0), 0.5 * w

    def _points(self, kin: Kinematics, derivatives: int) -> tuple[FloatArray, ...]:
        if max(self.links) > kin.chain.n:
            raise ModelError(f"obstacle_clearance.links: {list(self.links)} outside 1..{kin.chain.n}")
        s, w = self._nodes()
        k = np.array(self.links)
        p = kin.positions
        a, b = p[..., k - 1, :], p[..., k, :]  # (..., L, 2)
        q = a[..., :, None, :] + s[:, None] * (b - a)[..., :, None, :]  # (..., L, S, 2)
        if derivatives == 0:
            return q, w
        first, second = position_derivatives(p)
        dq = first[..., k - 1, None, :, :] * (1 - s)[:, None, None] + first[..., k, None, :, :] * s[:, None, None]
        if derivatives == 1:
            return q, w, dq
        s4 = s[:, None, None, None]
        d2q = second[..., k - 1, None, :, :, :] * (1 - s4) + second[..., k, None, :, :, :] * s4
        return q, w, dq, d2q

    def value(self, kin: Kinematics) -> FloatArray:
        q, w = self._points(kin, 0)
        rho = np.maximum(np.sum((q - self.center) ** 2, axis=-1), 1e-300)
        return np.sum(w * np.log(rho), axis=(-1, -2))

    def gradient(self, kin: Kinematics) -> FloatArray:
        q, w, dq = self._points(kin, 1)
        e = q - self.center
        rho = np.maximum(np.sum(e * e, axis=-1), 1e-300)
        grad_rho = 2.0 * np.einsum("...a,...al->...l", e, dq)
        return np.sum((w / rho)[..., None] * grad_rho, axis=(-2, -3))

    def hessian(self, kin: Kinematics) -> FloatArray:
        q, w, dq, d2q = self._points(kin, 2)
        e = q - self.center
        rho = np.maximum(np.sum(e * e, axis=-1), 1e-300)
        grad_rho = 2.0 * np.einsum("...a,...al->...l", e, dq)
        hess_rho = 2.0 * np.einsum("...al,...am->...lm", dq, dq) + 2.0 * np.einsum("...a,...alm->...lm", e, d2q)
        term = (
            hess_rho / rho[..., None, None]
            - grad_rho[..., :, None] * grad_rho[..., None, :] / rho[..., None, None] ** 2
        )
        return np.sum(w[:, None, None] * term, axis=(-3, -4))


@dataclass(frozen=True, eq=False)
class JointLimitMargin:
    """g = -sum_i log(4 (theta_i - l_i)(h_i - theta_i) / (h_i - l_i)^2): a log barrier on the joint limits.

    Zero when every joint sits mid-range, growing to +infinity at a limit; C-infinity inside the
    limits. Minimize it to keep every joint away from its limits. With a = theta - l, b = h - theta:
        grad g_i = -1/a_i + 1/b_i,   Hess g = diag(1/a_i^2 + 1/b_i^2).
    Outside the limits (a or b <= 0) both are floored at FLOOR of the range, so the values stay
    finite and the gradient still points back inside.
    """

    low: FloatArray
    high: FloatArray

    FLOOR = 1e-9

    def __post_init__(self) -> None:
        object.__setattr__(self, "low", np.asarray(self.low, dtype=float))
        object.__setattr__(self, "high", np.asarray(self.high, dtype=float))
        if np.any(self.high <= self.low):
            raise ModelError("joint_limit_margin: every joint needs low < high")

    def _gaps(self, kin: Kinematics) -> tuple[FloatArray, FloatArray]:
        floor = self.FLOOR * (self.high - self.low)
        return np.maximum(kin.theta - self.low, floor), np.maximum(self.high - kin.theta, floor)

    def value(self, kin: Kinematics) -> FloatArray:
        a, b = self._gaps(kin)
        return -np.sum(np.log(4.0 * a * b / (self.high - self.low) ** 2), axis=-1)

    def gradient(self, kin: Kinematics) -> FloatArray:
        a, b = self._gaps(kin)
        return -1.0 / a + 1.0 / b

    def hessian(self, kin: Kinematics) -> FloatArray:
        a, b = self._gaps(kin)
        return (1.0 / a**2 + 1.0 / b**2)[..., :, None] * np.eye(kin.chain.n)


@dataclass(frozen=True, eq=False)
class WeightedSum:
    """g = sum_k w_k g_k: several objectives in one criterion (gradients and Hessians summed)."""

    terms: tuple[tuple[float, Criterion], ...]

    def __post_init__(self) -> None:
        if not self.terms:
            raise ModelError("sum: needs at least one weighted criterion")

    def _total(self, part: Callable[[Criterion], FloatArray]) -> FloatArray:
        weight, first = self.terms[0]
        out = weight * part(first)
        for weight, criterion in self.terms[1:]:
            out = out + weight * part(criterion)
        return out

    def value(self, kin: Kinematics) -> FloatArray:
        return self._total(lambda c: c.value(kin))

    def gradient(self, kin: Kinematics) -> FloatArray:
        return self._total(lambda c: c.gradient(kin))

    def hessian(self, kin: Kinematics) -> FloatArray:
        return self._total(lambda c: c.hessian(kin))
