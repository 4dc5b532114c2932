"""Spatial serial chain (revolute and prismatic joints) by the product of exponentials, batched.

Conventions (URDF): joint k has a fixed origin transform O_k from the frame of the joint before
it (after that joint's motion; the base frame for k = 1) and a unit axis a_k in its own frame.
With T_0 = I and, for k = 1..n,

    F_k = T_{k-1} O_k                         (joint k's frame at its own zero)
    T_k = F_k exp(theta_k [a_k])              (revolute: a rotation about a_k; prismatic: a slide)

the tip frame is T_n E (E the fixed tip offset). In world coordinates joint k sits at
q_k = origin of F_k and turns about (or slides along) w_k = R(F_k) a_k. The points of the chain
are p_{k-1} = q_k (k = 1..n) and p_n = the tip, so link k runs from joint k to joint k + 1.

The task is the tip position x = p_n (m = 3). Its derivatives, with J_k the k-th column:

    J_k                = w_k x (p_n - q_k)  (revolute),  w_k  (prismatic)
    dJ_k / dtheta_l    = w_a x J_b            with a = min(k, l), b = max(k, l), when joint a is
                                            revolute, else 0 (the Lie bracket of the twists)
    d2J_k / dl dq      = [q < a, revolute q] (w_q x w_a) x J_b + w_a x dJ_b / dtheta_q

tests/kinematics/test_spatial.py checks the pose and J against Pinocchio on every shipped robot
and random chains, and dJ and d2J against central differences.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.errors import ModelError

if TYPE_CHECKING:
    from xjac.kinematics.cache import Kinematics


def rotation(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Rodrigues: rotations by `angle` (...,) about the unit `axis` (3,), shape (..., 3, 3)."""
    x, y, z = (float(v) for v in axis)
    c, s = np.cos(angle), np.sin(angle)
    v = 1.0 - c
    out = np.empty(np.shape(angle) + (3, 3))
    out[..., 0, 0], out[..., 0, 1], out[..., 0, 2] = c + x * x * v, x * y * v - z * s, x * z * v + y * s
    out[..., 1, 0], out[..., 1, 1], out[..., 1, 2] = y * x * v + z * s, c + y * y * v, y * z * v - x * s
    out[..., 2, 0], out[..., 2, 1], out[..., 2, 2] = z * x * v - y * s, z * y * v + x * s, c + z * z * v
    return out


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b over the last axis (3), broadcast (written out: np.cross is slow on tiny vectors)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


@dataclass(frozen=True, eq=False)
class SpatialChain:
    """A serial chain in three-space: `origins` (n, 4, 4) the joints' fixed transforms O_k,
    `axes` (n, 3) their unit axes, `prismatic` (n,) which ones slide, `tip` (4, 4) the fixed tip
    offset E, `names` the joints' names, `slide_bound` the largest |theta| a prismatic joint reaches
    [length] (its limits), for the reach."""

    origins: FloatArray
    axes: FloatArray
    prismatic: tuple[bool, ...]
    tip: FloatArray
    names: tuple[str, ...] = ()
    slide_bound: float = 0.0

    def __post_init__(self) -> None:
        origins, axes, tip = (np.asarray(v, dtype=float) for v in (self.origins, self.axes, self.tip))
        n = axes.shape[0] if axes.ndim == 2 else 0
        if n < 1 or axes.shape != (n, 3) or origins.shape != (n, 4, 4) or tip.shape != (4, 4):
            raise ModelError("mechanism: a spatial chain needs n >= 1 joints with (4, 4) origins and 3-vector axes")
        if len(self.prismatic) != n:
            raise ModelError("mechanism: one prismatic flag per joint")
        if not (np.all(np.isfinite(origins)) and np.all(np.isfinite(axes)) and np.all(np.isfinite(tip))):
            raise ModelError("mechanism: every joint origin and axis must be finite")
        norms = np.linalg.norm(axes, axis=-1)
        if np.any(norms < 1e-9):
            raise ModelError("mechanism: a joint axis is zero")
        object.__setattr__(self, "origins", frozen(origins))
        object.__setattr__(self, "axes", frozen(axes / norms[:, None]))
        object.__setattr__(self, "tip", frozen(tip))
        object.__setattr__(self, "prismatic", tuple(bool(p) for p in self.prismatic))
        object.__setattr__(self, "names", tuple(self.names) or tuple(f"joint{k + 1}" for k in range(n)))
        if len(self.names) != n:
            raise ModelError("mechanism: one name per joint")

    @property
    def n(self) -> int:
        return int(self.axes.shape[0])

    @property
    def m(self) -> int:
        """The task is the tip position: 3 rows."""
        return 3

    @property
    def dimension(self) -> int:
        return 3

    @property
    def angular_task(self) -> bool:
        return False

    @property
    def redundancy(self) -> int:
        return self.n - self.m

    @property
    def link_lengths(self) -> FloatArray:
        """|p_k - p_{k-1}| at theta = 0 (constant for revolute joints), (n,)."""
        p = self.joint_positions(np.zeros(self.n))
        return frozen(np.linalg.norm(np.diff(p, axis=0), axis=-1))

    @property
    def reach(self) -> float:
        """The sum of the link lengths and the prismatic joints' travel: no tip gets farther from
        the first joint. Never below a small positive floor (a chain of coincident joints)."""
        return float(max(self.link_lengths.sum() + self.slide_bound * sum(self.prismatic), 1e-9))

    @property
    def task_scale(self) -> FloatArray:
        return np.full(3, self.reach)

    def frames(self, theta: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """World joint origins q (..., n, 3), axes w (..., n, 3) and the tip frame (..., 4, 4)."""
        theta = np.asarray(theta, dtype=float)
        batch = theta.shape[:-1]
        R = np.broadcast_to(np.eye(3), batch + (3, 3))
        t = np.zeros(batch + (3,))
        q, w = np.empty(batch + (self.n, 3)), np.empty(batch + (self.n, 3))
        for k in range(self.n):
            origin = self.origins[k]
            t = t + R @ origin[:3, 3]
            R = R @ origin[:3, :3]
            q[..., k, :], w[..., k, :] = t, R @ self.axes[k]
            if self.prismatic[k]:
                t = t + theta[..., k, None] * w[..., k, :]
            else:
                R = R @ rotation(self.axes[k], theta[..., k])
        frame = np.zeros(batch + (4, 4))
        frame[..., :3, :3] = R @ self.tip[:3, :3]
        frame[..., :3, 3] = t + R @ self.tip[:3, 3]
        frame[..., 3, 3] = 1.0
        return q, w, frame

    def link_transforms(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Each link frame relative to the one before it (link k: O_k exp(theta_k [a_k])):
        translations (..., n, 3) and rotations (..., n, 3, 3)."""
        theta = np.asarray(theta, dtype=float)
        shape = theta.shape[:-1] + (self.n,)
        t = np.broadcast_to(self.origins[:, :3, 3], shape + (3,)).copy()
        R = np.broadcast_to(self.origins[:, :3, :3], shape + (3, 3)).copy()
        for k in range(self.n):
            if self.prismatic[k]:
                t[..., k, :] += theta[..., k, None] * (self.origins[k, :3, :3] @ self.axes[k])
            else:
                R[..., k, :, :] = R[..., k, :, :] @ rotation(self.axes[k], theta[..., k])
        return t, R

    def joint_positions(self, theta: FloatArray) -> FloatArray:
        q, _, frame = self.frames(theta)
        return np.concatenate([q, frame[..., None, :3, 3]], axis=-2)

    def task_value(self, theta: FloatArray) -> FloatArray:
        return self.frames(theta)[2][..., :3, 3]

    def task_difference(self, value: FloatArray, target: FloatArray) -> FloatArray:
        return np.asarray(value, dtype=float) - target

    def task_error(self, value: FloatArray, target: FloatArray) -> FloatArray:
        return np.asarray(np.linalg.norm(self.task_difference(value, target), axis=-1), dtype=float)

    # Kinematics hooks (model.ChainModel): one pass over the joints serves q, w and the tip.
    def _packed(self, kin: Kinematics) -> FloatArray:
        """q_1..q_n, w_1..w_n and the tip in one array (..., 2n + 1, 3), made once per batch."""

        def make() -> FloatArray:
            q, w, frame = self.frames(kin.theta)
            return np.concatenate([q, w, frame[..., None, :3, 3]], axis=-2)

        return kin.memo("spatial_frames", make)

    def _frames(self, kin: Kinematics) -> tuple[FloatArray, FloatArray]:
        packed = self._packed(kin)
        return packed[..., : self.n, :], packed[..., self.n : 2 * self.n, :]

    def positions_of(self, kin: Kinematics) -> FloatArray:
        packed = self._packed(kin)
        return np.concatenate([packed[..., : self.n, :], packed[..., -1:, :]], axis=-2)

    def tip_of(self, kin: Kinematics) -> FloatArray:
        return kin.position

    def jacobian_of(self, kin: Kinematics) -> FloatArray:
        q, w = self._frames(kin)
        columns = cross(w, kin.position[..., None, :] - q)  # (..., n, 3)
        for k in range(self.n):
            if self.prismatic[k]:
                columns[..., k, :] = w[..., k, :]
        return np.swapaxes(columns, -1, -2)

    def _revolute(self) -> FloatArray:
        return np.array([0.0 if p else 1.0 for p in self.prismatic])

    def hessian_of(self, kin: Kinematics) -> FloatArray:
        _, w = self._frames(kin)
        J = np.swapaxes(kin.J, -1, -2)  # (..., n, 3): J_k
        idx = np.arange(self.n)
        a, b = np.minimum.outer(idx, idx), np.maximum.outer(idx, idx)  # (n, n)
        H = cross(w[..., a, :], J[..., b, :]) * self._revolute()[a][..., None]  # (..., k, l, 3)
        return np.moveaxis(H, -1, -3)

    def third_of(self, kin: Kinematics) -> FloatArray:
        _, w = self._frames(kin)
        J = np.swapaxes(kin.J, -1, -2)  # (..., n, 3)
        H = np.moveaxis(kin.H, -3, -1)  # (..., k, l, 3): dJ_k / dtheta_l
        idx = np.arange(self.n)
        k, other, q = np.meshgrid(idx, idx, idx, indexing="ij")
        a, b = np.minimum(k, other), np.maximum(k, other)
        revolute = self._revolute()
        turns = ((q < a) * revolute[q] * revolute[a])[..., None]  # (n, n, n, 1)
        dw = cross(w[..., q, :], w[..., a, :])  # d w_a / d theta_q where it turns
        T = turns * cross(dw, J[..., b, :]) + revolute[a][..., None] * cross(w[..., a, :], H[..., b, q, :])
        return np.moveaxis(T, -1, -4)
