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
from xjac.redundancy.criteria import gauss_nodes

CORES = ("point", "line", "segment")


def node_motion(
    chain: SpatialChain, kin: Kinematics, links: tuple[int, ...], q: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """dq/dtheta (..., L, S, 3, n) and d2q/dtheta2 (..., L, S, 3, n, n) of points q (..., L, S, 3)
    carried by links `links` (1-based; a point of link k moves with joints 1..k), zero past each link."""
    origins, axes = chain.joint_frames(kin)  # (..., n, 3)
    n = chain.n
    lever = q[..., None, :] - origins[..., None, None, :, :]  # (..., L, S, n, 3): q - q_l
    moving = (np.arange(n)[None, :] < np.array(links)[:, None]).astype(float)  # (L, n): l <= k
    first = cross(axes[..., None, None, :, :], lever) * moving[:, None, :, None]  # (..., L, S, n, 3)
    idx = np.arange(n)
    low, high = np.minimum.outer(idx, idx), np.maximum.outer(idx, idx)
    inner = cross(axes[..., None, None, high, :], lever[..., high, :])  # w_b x (q - q_b): (..., L, S, n, n, 3)
    second = cross(axes[..., None, None, low, :], inner)
    both = moving[:, :, None] * moving[:, None, :]  # (L, n, n)
    second = second * both[:, None, :, :, None]
    return np.moveaxis(first, -1, -2), np.moveaxis(second, -1, -3)


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True, eq=False)
class AxisLineDistance:
    """Figure 3's class IV criterion in three-space: the squared distance between the line of link
    `link` (through p_{k-1} and p_k) and a cylinder's axis (the line through `c` along unit `a`).

    With e = p_{k-1} - c, v = p_k - p_{k-1}, s = e . (v x a) and N = |v x a|^2, g = s^2 / N. In
    z = (e, v): grad s = (v x a, a x e), Hess s = [[0, -[a]x], [[a]x, 0]], grad N = (0, 2 P v),
    Hess N = [[0, 0], [0, 2 P]] (P = I - a a^T), and
        Hess g = 2 grad s grad s^T / N + 2 s Hess s / N - 2 s (grad s grad N^T + grad N grad s^T) / N^2
                 - s^2 Hess N / N^2 + 2 s^2 grad N grad N^T / N^3,
    carried to theta by the points' motion (node_motion). For a cylinder parallel to a planar
    triple's axes and the triple's last bar, this is the paper's Example 3.2 distance in the triple's
    plane. Undefined where the link is parallel to the axis (N = 0: no unique distance)."""

    link: int
    c: FloatArray
    a: FloatArray

    def __post_init__(self) -> None:
        if self.link < 1:
            raise ModelError(f"link_line_distance.link: must be >= 1, got {self.link}")
        object.__setattr__(self, "c", frozen(np.asarray(self.c, dtype=float).reshape(3)))
        a = np.asarray(self.a, dtype=float).reshape(3)
        object.__setattr__(self, "a", frozen(a / np.linalg.norm(a)))

    def _parts(self, kin: Kinematics) -> tuple[FloatArray, ...]:
        chain = kin.chain
        if not isinstance(chain, SpatialChain) or any(chain.prismatic) or self.link > chain.n:
            raise ModelError("link_line_distance: needs a spatial chain of revolute joints with that link")
        p = kin.positions
        x0, x1 = p[..., self.link - 1, :], p[..., self.link, :]
        e, v = x0 - self.c, x1 - x0
        n_vec = cross(v, np.broadcast_to(self.a, v.shape))
        s = np.sum(e * n_vec, -1)
        N = np.maximum(np.sum(n_vec * n_vec, -1), 1e-300)
        grad_s = np.concatenate([n_vec, cross(np.broadcast_to(self.a, e.shape), e)], -1)
        P = np.eye(3) - np.outer(self.a, self.a)
        grad_N = np.concatenate([np.zeros_like(v), 2.0 * v @ P], -1)
        return x0, x1, s, N, grad_s, grad_N

    def value(self, kin: Kinematics) -> FloatArray:
        _, _, s, N, _, _ = self._parts(kin)
        return s * s / N

    def _motion(self, kin: Kinematics, x0: FloatArray, x1: FloatArray) -> tuple[FloatArray, FloatArray]:
        """d(x0, x1)/dtheta (..., 6, n) and its second derivative (..., 6, n, n)."""
        q = np.stack([x0, x1], axis=-2)[..., None, :, :]  # (..., 1, 2, 3)
        first, second = node_motion(kin.chain, kin, (self.link,), q)  # type: ignore[arg-type]
        shape = first.shape[:-4]
        return first.reshape(shape + (6, first.shape[-1])), second.reshape(shape + (6,) + second.shape[-2:])

    @staticmethod
    def _to_points(grad_z: FloatArray) -> FloatArray:
        """grad over (e, v) -> grad over (x0, x1): e = x0 - c, v = x1 - x0."""
        return np.concatenate([grad_z[..., :3] - grad_z[..., 3:], grad_z[..., 3:]], -1)

    def gradient(self, kin: Kinematics) -> FloatArray:
        x0, x1, s, N, grad_s, grad_N = self._parts(kin)
        grad_z = (2.0 * s / N)[..., None] * grad_s - (s * s / (N * N))[..., None] * grad_N
        dX, _ = self._motion(kin, x0, x1)
        return np.einsum("...a,...an->...n", self._to_points(grad_z), dX)

    def hessian(self, kin: Kinematics) -> FloatArray:
        x0, x1, s, N, grad_s, grad_N = self._parts(kin)
        K = _skew(self.a)
        P = np.eye(3) - np.outer(self.a, self.a)
        hess_s = np.zeros((6, 6))
        hess_s[:3, 3:], hess_s[3:, :3] = -K, K
        hess_N = np.zeros((6, 6))
        hess_N[3:, 3:] = 2.0 * P
        outer = lambda u, w: u[..., :, None] * w[..., None, :]  # noqa: E731
        sN = (s / N)[..., None, None]
        hess_z = (
            2.0 * outer(grad_s, grad_s) / N[..., None, None]
            + 2.0 * sN * hess_s
            - 2.0 * sN / N[..., None, None] * (outer(grad_s, grad_N) + outer(grad_N, grad_s))
            - (sN**2) * hess_N
            + 2.0 * (sN**2) / N[..., None, None] * outer(grad_N, grad_N)
        )
        grad_z = (2.0 * s / N)[..., None] * grad_s - (s * s / (N * N))[..., None] * grad_N
        M = np.block([[np.eye(3), np.zeros((3, 3))], [-np.eye(3), np.eye(3)]])
        hess_x = M.T @ hess_z @ M
        dX, ddX = self._motion(kin, x0, x1)
        return np.einsum("...an,...ab,...bm->...nm", dX, hess_x, dX) + np.einsum(
            "...a,...anm->...nm", self._to_points(grad_z), ddX
        )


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
        s, w = gauss_nodes(self.nodes)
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
        return node_motion(self._chain(kin), kin, self.links, q)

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
