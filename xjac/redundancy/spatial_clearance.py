"""Keep a spatial chain's links away from a solid: the smooth criterion behind obstacle_clearance
for URDF arms (the planar one is criteria.ObstacleClearance).

    g = sum over links k, Gauss-Legendre nodes j of w_j log rho(q_kj)

q_kj = (1 - s_j) p_{k-1} + s_j p_k are nodes on link k (1-based, the links in `links`), rho the
squared distance from q to the obstacle's core: the sphere's centre (a point), the cylinder's axis
(a line), the capsule's segment. Maximizing g pushes every listed link's nodes off the core.

Derivatives. A node of link k moves with joints 1..k (all revolute): with q_l, w_l joint l's world
origin and axis,
    dq / dtheta_l               = w_l x (q - q_l)                          (l <= k, else 0)
    d2q / dtheta_l dtheta_m     = w_a x (w_b x (q - q_b)),  a = min(l, m), b = max(l, m) <= k
(the second by the Jacobi identity, as the tip's dJ/dtheta in kinematics/spatial.py). With
grad_q rho and Hess_q rho of the core (point: 2 e and 2 I with e = q - c; line: 2 P e and 2 P with
P = I - a a^T; segment: the point's or the line's, by the closest part),
    grad g = sum w (grad_q rho . dq) / rho
    Hess g = sum w [(dq^T Hess_q rho dq + sum_a (grad_q rho)_a d2q_a) / rho - (grad rho)(grad rho)^T / rho^2].
The capsule's rho is C1 (its Hessian jumps where the closest point passes an end); the point's and
the line's are smooth. tests/redundancy/test_spatial_clearance.py checks both against central
differences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import SpatialChain, cross
from xjac.redundancy.criteria import _gauss_nodes

CORES = ("point", "line", "segment")


@dataclass(frozen=True, eq=False)
class SpatialClearance:
    """obstacle_clearance of a spatial chain: `core` is point (sphere), line (cylinder) or segment
    (capsule), with `a` its point (the line's point, the segment's start) and `b` the line's unit
    axis or the segment's end."""

    core: str
    a: FloatArray
    b: FloatArray
    links: tuple[int, ...]
    nodes: int = 6

    def __post_init__(self) -> None:
        if self.core not in CORES:
            raise ModelError(f"obstacle_clearance: unknown core {self.core!r}")
        object.__setattr__(self, "a", frozen(np.asarray(self.a, dtype=float).reshape(3)))
        b = np.asarray(self.b, dtype=float).reshape(3)
        if self.core == "line":
            b = b / np.linalg.norm(b)
        object.__setattr__(self, "b", frozen(b))
        if not self.links or min(self.links) < 1:
            raise ModelError(f"obstacle_clearance.links: links are numbered from 1, got {list(self.links)}")

    def _chain(self, kin: Kinematics) -> SpatialChain:
        chain = kin.chain
        if not isinstance(chain, SpatialChain) or any(chain.prismatic):
            raise ModelError("obstacle_clearance: a spatial criterion needs a spatial chain of revolute joints")
        if max(self.links) > chain.n:
            raise ModelError(f"obstacle_clearance.links: {list(self.links)} outside 1..{chain.n}")
        return chain

    def _nodes(self, kin: Kinematics) -> tuple[FloatArray, FloatArray]:
        """The nodes q (..., L, S, 3) and their weights (S,)."""
        self._chain(kin)
        s, w = _gauss_nodes(self.nodes)
        k = np.array(self.links)
        p = kin.positions
        start, end = p[..., k - 1, :], p[..., k, :]
        return start[..., :, None, :] + s[:, None] * (end - start)[..., :, None, :], w

    def _rho(self, q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """rho (...), grad_q rho (..., 3), Hess_q rho (..., 3, 3) of the core."""
        e = q - self.a
        eye = np.broadcast_to(np.eye(3), q.shape + (3,))
        if self.core == "point":
            return np.sum(e * e, -1), 2.0 * e, 2.0 * eye
        if self.core == "line":
            P = np.eye(3) - np.outer(self.b, self.b)
            r = e @ P
            return np.sum(r * r, -1), 2.0 * r, np.broadcast_to(2.0 * P, q.shape + (3,))
        d = self.b - self.a
        length2 = float(d @ d)
        s = np.clip((e @ d) / max(length2, 1e-300), 0.0, 1.0)
        r = e - s[..., None] * d
        inner = ((s > 0.0) & (s < 1.0))[..., None, None]
        P = np.eye(3) - np.outer(d, d) / max(length2, 1e-300)
        return np.sum(r * r, -1), 2.0 * r, np.where(inner, 2.0 * P, 2.0 * eye)

    def _moves(self, kin: Kinematics, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """dq/dtheta (..., L, S, 3, n) and d2q/dtheta2 (..., L, S, 3, n, n), zero past each link."""
        chain = self._chain(kin)
        origins, axes = chain.joint_frames(kin)  # (..., n, 3)
        n = chain.n
        lever = q[..., None, :] - origins[..., None, None, :, :]  # (..., L, S, n, 3): q - q_l
        moving = (np.arange(n)[None, :] < np.array(self.links)[:, None]).astype(float)  # (L, n): l <= k
        first = cross(axes[..., None, None, :, :], lever) * moving[:, None, :, None]  # (..., L, S, n, 3)
        idx = np.arange(n)
        low, high = np.minimum.outer(idx, idx), np.maximum.outer(idx, idx)
        inner = cross(axes[..., None, None, high, :], lever[..., high, :])  # w_b x (q - q_b): (..., L, S, n, n, 3)
        second = cross(axes[..., None, None, low, :], inner)
        both = moving[:, :, None] * moving[:, None, :]  # (L, n, n)
        second = second * both[:, None, :, :, None]
        return np.moveaxis(first, -1, -2), np.moveaxis(second, -1, -3)

    def value(self, kin: Kinematics) -> FloatArray:
        q, w = self._nodes(kin)
        rho = np.maximum(self._rho(q)[0], 1e-300)
        return np.sum(w * np.log(rho), axis=(-1, -2))

    def gradient(self, kin: Kinematics) -> FloatArray:
        q, w = self._nodes(kin)
        rho, grad_q, _ = self._rho(q)
        dq, _ = self._moves(kin, q)
        grad_rho = np.einsum("...a,...an->...n", grad_q, dq)
        return np.sum((w[:, None] * grad_rho / np.maximum(rho, 1e-300)[..., None]), axis=(-2, -3))

    def hessian(self, kin: Kinematics) -> FloatArray:
        q, w = self._nodes(kin)
        rho, grad_q, hess_q = self._rho(q)
        rho = np.maximum(rho, 1e-300)
        dq, ddq = self._moves(kin, q)
        grad_rho = np.einsum("...a,...an->...n", grad_q, dq)
        hess_rho = np.einsum("...an,...ab,...bm->...nm", dq, hess_q, dq) + np.einsum("...a,...anm->...nm", grad_q, ddq)
        terms = (
            hess_rho / rho[..., None, None]
            - grad_rho[..., :, None] * grad_rho[..., None, :] / (rho**2)[..., None, None]
        )
        return np.sum(w[:, None, None] * terms, axis=(-3, -4))
