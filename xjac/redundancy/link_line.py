"""The link-line distance of a URDF arm (link_line_distance with a cylinder): Figure 3's class IV
criterion in three-space, the squared distance between a link's line and a cylinder's axis (the
planar one is criteria.LinkLineDistance; obstacle clearance for both kinds is
criteria.ObstacleClearance)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.errors import ModelError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import SpatialChain, cross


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
    carried to theta by the points' motion (the chain's point_motion and point_curvature). For a cylinder parallel to a planar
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

    def _motion(self, kin: Kinematics, x0: FloatArray, x1: FloatArray) -> FloatArray:
        """d(x0, x1)/dtheta (..., 6, n)."""
        first = kin.chain.point_motion(kin, (self.link,), self._points(x0, x1))
        return first.reshape(first.shape[:-4] + (6, first.shape[-1]))

    @staticmethod
    def _points(x0: FloatArray, x1: FloatArray) -> FloatArray:
        return np.stack([x0, x1], axis=-2)[..., None, :, :]  # (..., 1, 2, 3): the link's ends

    @staticmethod
    def _to_points(grad_z: FloatArray) -> FloatArray:
        """grad over (e, v) -> grad over (x0, x1): e = x0 - c, v = x1 - x0."""
        return np.concatenate([grad_z[..., :3] - grad_z[..., 3:], grad_z[..., 3:]], -1)

    def gradient(self, kin: Kinematics) -> FloatArray:
        x0, x1, s, N, grad_s, grad_N = self._parts(kin)
        grad_z = (2.0 * s / N)[..., None] * grad_s - (s * s / (N * N))[..., None] * grad_N
        dX = self._motion(kin, x0, x1)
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
        dX = self._motion(kin, x0, x1)
        u = self._to_points(grad_z).reshape(x0.shape[:-1] + (1, 2, 3))
        curvature = kin.chain.point_curvature(kin, (self.link,), self._points(x0, x1), u)
        return np.einsum("...an,...ab,...bm->...nm", dX, hess_x, dX) + curvature
