"""Criteria g(theta) to optimize along the self-motion: value, gradient and Hessian, batched.

Every criterion maps theta (..., n) to g (...,), grad g (..., n) and the Hessian (..., n, n);
`optimal` in constraints.py turns any of them into G = N^T grad g (Theorem 3.1), whose row
dG/dtheta needs the Hessian. Each class's docstring gives its formula and the derivation of its
derivatives (ObstacleClearance: the criterion for obstacles of every class); tests check every
gradient and Hessian against central differences.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from xjac.arrays import FloatArray, frozen
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import jjt


class Criterion(Protocol):
    """What the planner needs of a criterion."""

    def value(self, kin: Kinematics) -> FloatArray: ...

    def gradient(self, kin: Kinematics) -> FloatArray: ...

    def hessian(self, kin: Kinematics) -> FloatArray: ...


def _det3(a: FloatArray, b: FloatArray, c: FloatArray) -> FloatArray:
    """det [a; b; c] = a . (b x c) of row vectors (..., 3), broadcast."""
    return (
        a[..., 0] * (b[..., 1] * c[..., 2] - b[..., 2] * c[..., 1])
        + a[..., 1] * (b[..., 2] * c[..., 0] - b[..., 0] * c[..., 2])
        + a[..., 2] * (b[..., 0] * c[..., 1] - b[..., 1] * c[..., 0])
    )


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
    product rule; the Hessian uses the chain's third derivatives. J is the tip-position Jacobian
    (with a tip-orientation task too: the position manipulability). For a spatial tip (M 3 x 3)
    det M is differentiated row by row (it is multilinear in the rows): exact at singular M too.
    """

    def value(self, kin: Kinematics) -> FloatArray:
        return np.linalg.det(jjt(kin.Jp))

    def _rows(self, kin: Kinematics) -> tuple[FloatArray, FloatArray, FloatArray]:
        """M = J J^T (..., d, d), dM (..., d, d, n), ddM (..., d, d, n, n) of the tip-position Jacobian."""
        J, dJ, ddJ = kin.Jp, kin.Hp, kin.Tp
        M, dM = jjt(J), self._dM(J, dJ)
        # ddM_ablq = T_aklq J_bk + H_akl H_bkq + (the same with a, b swapped, and with l, q swapped)
        first = np.einsum("...aklq,...bk->...ablq", ddJ, J)
        second = np.einsum("...akl,...bkq->...ablq", dJ, dJ)
        ddM = first + np.swapaxes(first, -3, -4) + second + np.swapaxes(second, -1, -2)
        return M, dM, ddM

    def _gradient3(self, kin: Kinematics) -> FloatArray:
        """d det M / dtheta_l for 3 x 3 M: one row at a time replaced by its derivative (det is
        multilinear in the rows), exact wherever M is, singular or not."""
        J = kin.Jp
        M, dM = jjt(J), self._dM(J, kin.Hp)  # no third derivatives: the gradient needs none
        rows = [M[..., r, None, :] for r in range(3)]  # (..., 1, 3) against (..., n, 3) derivatives
        d = [np.moveaxis(dM[..., r, :, :], -1, -2) for r in range(3)]
        return _det3(d[0], rows[1], rows[2]) + _det3(rows[0], d[1], rows[2]) + _det3(rows[0], rows[1], d[2])

    def _hessian3(self, kin: Kinematics) -> FloatArray:
        M, dM, ddM = self._rows(kin)
        row = [M[..., r, None, None, :] for r in range(3)]  # (..., 1, 1, 3)
        d_l = [np.moveaxis(dM[..., r, :, :], -1, -2)[..., :, None, :] for r in range(3)]  # (..., n, 1, 3)
        d_q = [np.moveaxis(dM[..., r, :, :], -1, -2)[..., None, :, :] for r in range(3)]  # (..., 1, n, 3)
        dd = [np.moveaxis(ddM[..., r, :, :, :], -3, -1) for r in range(3)]  # (..., n, n, 3)
        out = _det3(dd[0], row[1], row[2]) + _det3(row[0], dd[1], row[2]) + _det3(row[0], row[1], dd[2])
        for r, s in ((0, 1), (1, 0), (0, 2), (2, 0), (1, 2), (2, 1)):
            parts = list(row)
            parts[r], parts[s] = d_l[r], d_q[s]
            out = out + _det3(*parts)
        return out

    def _dM(self, J: FloatArray, dJ: FloatArray) -> FloatArray:
        # dJ: (..., 2, n, L) -> dM: (..., 2, 2, L)
        return np.einsum("...akl,...bk->...abl", dJ, J) + np.einsum("...ak,...bkl->...abl", J, dJ)

    def gradient(self, kin: Kinematics) -> FloatArray:
        if kin.chain.dimension == 3:
            return self._gradient3(kin)
        J, dJ = kin.Jp, kin.Hp
        M, dM = jjt(J), self._dM(J, dJ)
        return (
            dM[..., 0, 0, :] * M[..., 1, 1, None]
            + M[..., 0, 0, None] * dM[..., 1, 1, :]
            - 2.0 * M[..., 0, 1, None] * dM[..., 0, 1, :]
        )

    def hessian(self, kin: Kinematics) -> FloatArray:
        if kin.chain.dimension == 3:
            return self._hessian3(kin)
        M, dM, ddM = self._rows(kin)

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
        u = (p[..., k, :] - p[..., k - 1, :]) / kin.chain.link_lengths[k - 1]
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

    `center` and `width` are per joint (the task's defaults: the midpoint and half-range of the
    joint limits, else 0 and pi). Minimize it to keep joints centred.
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


@functools.lru_cache(maxsize=16)
def gauss_nodes(count: int) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights on [0, 1] (read-only: shared by every call)."""
    s, w = np.polynomial.legendre.leggauss(count)
    return frozen(0.5 * (s + 1.0)), frozen(0.5 * w)


CORES = ("point", "line", "segment")


@functools.lru_cache(maxsize=64)
def _link_index(links: tuple[int, ...]) -> NDArray[np.int_]:
    """The links' numbers as a read-only index array (made once per tuple)."""
    found = np.array(links)
    found.flags.writeable = False
    return found


@dataclass(frozen=True, eq=False)
class ObstacleClearance:
    """Keep links away from an obstacle, for both chain kinds: g = sum over links k, nodes j of
    w_j log rho(q_kj).

    q_kj = (1 - s_j) p_{k-1} + s_j p_k are Gauss-Legendre nodes s_j on each link in `links`
    (1-based; the links the obstacle can impede), w_j their weights on [0, 1]; rho is the squared
    distance from q to the obstacle's `core`: `point` (a planar chain's disk, a sphere: its centre
    `a`), `line` (a cylinder: its axis through `a` along `b`) or `segment` (a capsule: from `a` to
    `b`). The sum is a quadrature of the mean log squared distance from the core to the link: it
    falls to -infinity as a link approaches the core, so maximizing it pushes every impeded link
    away, whatever the class of the obstacle. It is C-infinity wherever no node sits on a point or
    line core (the distance is floored there); a segment's rho is C1 (its Hessian jumps where the
    closest point passes an end).

    How a node moves with the joints is the chain's own (ChainModel.point_motion: planar
    R (q - p_l), spatial w_l x (q - q_l); point_curvature: their second derivatives, contracted). With grad_q rho and
    Hess_q rho of the core (point: 2 e and 2 I, e = q - a; line: 2 P e and 2 P, P = I - b b^T;
    segment: the point's or the line's, by the closest part),
        grad g = sum w (grad_q rho . dq) / rho,
        Hess g = sum w [(dq^T Hess_q rho dq + sum_c (grad_q rho)_c d2q_c) / rho - grad rho grad rho^T / rho^2].
    tests/redundancy check both kinds against central differences.
    """

    core: str
    a: FloatArray
    b: FloatArray
    links: tuple[int, ...]
    nodes: int = 6

    def __post_init__(self) -> None:
        if self.core not in CORES:
            raise ModelError(f"obstacle_clearance: unknown core {self.core!r}")
        a = np.asarray(self.a, dtype=float).ravel()
        b = np.asarray(self.b, dtype=float).reshape(a.shape)
        if self.core == "line":
            b = b / np.linalg.norm(b)
        object.__setattr__(self, "a", frozen(a))
        object.__setattr__(self, "b", frozen(b))
        if not self.links or min(self.links) < 1:
            raise ModelError(f"obstacle_clearance.links: links are numbered from 1, got {list(self.links)}")

    @classmethod
    def of_point(cls, center: FloatArray, links: tuple[int, ...], nodes: int = 6) -> ObstacleClearance:
        """Clearance to a point core (a planar disk's centre, a sphere's)."""
        center = np.asarray(center, dtype=float).ravel()
        return cls("point", center, np.zeros_like(center), links, nodes)

    def _nodes(self, kin: Kinematics) -> tuple[FloatArray, FloatArray]:
        """The nodes q (..., L, S, d) and their weights (S,)."""
        if max(self.links) > kin.chain.n:
            raise ModelError(f"obstacle_clearance.links: {list(self.links)} outside 1..{kin.chain.n}")
        if self.a.size != kin.chain.dimension:
            raise ModelError(f"obstacle_clearance: a {self.a.size}-D obstacle for a {kin.chain.dimension}-D chain")
        s, w = gauss_nodes(self.nodes)
        k = _link_index(self.links)
        p = kin.positions
        start, end = p[..., k - 1, :], p[..., k, :]
        return start[..., :, None, :] + s[:, None] * (end - start)[..., :, None, :], w

    def _residual(self, q: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """r = q minus its closest point of the core (..., d), so rho = |r|^2 and grad_q rho = 2 r;
        and the projector P with Hess_q rho = 2 P: None for I (a point), (d, d) for a line, per node
        (..., d, d) for a segment (I past its ends, I - v v^T / |v|^2 between)."""
        e = q - self.a
        if self.core == "point":
            return e, None
        d = q.shape[-1]
        if self.core == "line":
            P = np.eye(d) - np.outer(self.b, self.b)
            return e @ P, P
        v = self.b - self.a
        length2 = max(float(v @ v), 1e-300)
        s = np.clip((e @ v) / length2, 0.0, 1.0)
        inner = ((s > 0.0) & (s < 1.0))[..., None, None]
        return e - s[..., None] * v, np.where(inner, np.eye(d) - np.outer(v, v) / length2, np.eye(d))

    def value(self, kin: Kinematics) -> FloatArray:
        q, w = self._nodes(kin)
        r, _ = self._residual(q)
        rho = np.maximum(np.sum(r * r, axis=-1), 1e-300)
        return np.sum(w * np.log(rho), axis=(-1, -2))

    def _first(self, kin: Kinematics) -> tuple[Any, ...]:
        """The nodes, their residuals and motions and grad rho, made once per batch for this
        criterion (its gradient and Hessian share them: half the clearance's cost in a plan)."""
        name = f"clearance {id(self)}"
        kin.memo(name + " criterion", lambda: self)  # type: ignore[arg-type,return-value]  # kept: no other criterion takes its id
        return kin.memo(name, lambda: self._made_first(kin))  # type: ignore[arg-type,return-value]

    def _made_first(self, kin: Kinematics) -> tuple[Any, ...]:
        q, w = self._nodes(kin)
        r, P = self._residual(q)
        rho = np.maximum(np.sum(r * r, axis=-1), 1e-300)
        dq = kin.chain.point_motion(kin, self.links, q)
        grad_rho = 2.0 * r[..., 0, None] * dq[..., 0, :]  # (..., L, S, n): 2 r . dq, a sum over few coordinates
        for c in range(1, r.shape[-1]):
            grad_rho += 2.0 * r[..., c, None] * dq[..., c, :]
        return q, w, rho, r, P, dq, grad_rho

    def gradient(self, kin: Kinematics) -> FloatArray:
        _, w, rho, _, _, _, grad_rho = self._first(kin)
        return np.sum((w / rho)[..., None] * grad_rho, axis=(-2, -3))

    def hessian(self, kin: Kinematics) -> FloatArray:
        """The sums over the nodes are taken inside matrix products over the flattened nodes:
        dq^T 2 P dq = 2 (P dq)^T (P dq) (P a projector), the grad rho outer products likewise, and
        sum_c (grad_q rho)_c d2q_c contracted by the chain (point_curvature) with the nodes'
        weighted residuals."""
        q, w, rho, r, P, dq, grad_rho = self._first(kin)
        n = dq.shape[-1]
        lead = dq.shape[:-4]
        weight = w / rho  # (..., L, S)
        moved = dq if P is None else P @ dq  # (..., L, S, d, n)
        A = (np.sqrt(weight)[..., None, None] * moved).reshape(lead + (-1, n))
        B = ((np.sqrt(w) / rho)[..., None] * grad_rho).reshape(lead + (-1, n))
        curvature = kin.chain.point_curvature(kin, self.links, q, weight[..., None] * r)
        return 2.0 * (np.swapaxes(A, -1, -2) @ A) + 2.0 * curvature - np.swapaxes(B, -1, -2) @ B


@dataclass(frozen=True, eq=False)
class JointLimitMargin:
    """g = -sum_i log(4 (theta_i - l_i)(h_i - theta_i) / (h_i - l_i)^2): a log barrier on the joint limits.

    Zero when every joint sits mid-range, growing to +infinity at a limit; C-infinity inside the
    limits. Minimize it to keep every joint away from its limits. With a = theta - l, b = h - theta:
        grad g_i = -1/a_i + 1/b_i,   Hess g = diag(1/a_i^2 + 1/b_i^2).
    Outside the limits (a or b <= 0) both are floored at FLOOR of the range, so the values stay
    finite and the gradient still points back inside. A joint without limits (a URDF continuous
    joint: l = -inf, h = +inf) has no barrier: its term, gradient and Hessian are 0.
    """

    low: FloatArray
    high: FloatArray

    FLOOR = 1e-9

    def __post_init__(self) -> None:
        object.__setattr__(self, "low", np.asarray(self.low, dtype=float))
        object.__setattr__(self, "high", np.asarray(self.high, dtype=float))
        if np.any(self.high <= self.low):
            raise ModelError("joint_limit_margin: every joint needs low < high")

    @property
    def bounded(self) -> NDArray[np.bool_]:
        """(n,) whether each joint has both limits (the others have no barrier)."""
        return np.isfinite(self.low) & np.isfinite(self.high)

    def _gaps(self, kin: Kinematics) -> tuple[FloatArray, FloatArray, FloatArray]:
        """a, b and the range h - l, with an unlimited joint taken mid-range of [-1, 1] (its terms 0)."""
        bounded = self.bounded
        low, high = np.where(bounded, self.low, -1.0), np.where(bounded, self.high, 1.0)
        theta = np.where(bounded, kin.theta, 0.0)
        floor = self.FLOOR * (high - low)
        return np.maximum(theta - low, floor), np.maximum(high - theta, floor), high - low

    def value(self, kin: Kinematics) -> FloatArray:
        a, b, span = self._gaps(kin)
        return -np.sum(np.log(4.0 * a * b / span**2), axis=-1)

    def gradient(self, kin: Kinematics) -> FloatArray:
        a, b, _ = self._gaps(kin)
        return np.where(self.bounded, -1.0 / a + 1.0 / b, 0.0)

    def hessian(self, kin: Kinematics) -> FloatArray:
        a, b, _ = self._gaps(kin)
        return np.where(self.bounded, 1.0 / a**2 + 1.0 / b**2, 0.0)[..., :, None] * np.eye(kin.chain.n)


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
