"""Planar serial chain of n revolute joints: kinematics and its derivatives, batched.

Conventions (the paper's Figure 4): the base is at the origin, joint i turns link i by
theta_i [rad] relative to link i-1, so link i points along phi_i = theta_1 + ... + theta_i.
With R the rotation by +90 degrees and p_0 = 0, p_i = p_{i-1} + r_i (cos phi_i, sin phi_i),
the tip is f(theta) = p_n and

    J[:, k]          = R (p_n - p_{k-1})                          (column k of df/dtheta)
    d2f/dk dl        = R^2 (p_n - p_{max(k,l)-1}) = -(p_n - p_{max(k,l)-1})
    d3f/dk dl dq     = R^3 (p_n - p_{max(k,l,q)-1})

With `orientation`, the task is m = 3-dimensional: (f(theta), phi_n), the tip and the absolute
angle of the last link; its Jacobian gains a row of ones and its higher derivatives a zero row.
Without it the task is the tip alone (m = 2). The redundancy is n - m.

All functions take theta of shape (..., n) and broadcast over the leading axes.
Indices in code are 0-based; everything a user sees numbers joints and links from 1.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from xjac.arrays import FloatArray, frozen, wrap
from xjac.errors import ModelError
from xjac.kinematics.model import Cache, ChainModel, held_for, moved_by
from xjac.kinematics.tree import WORLD, TreeFrame


@dataclass(frozen=True, eq=False)
class Chain:
    """A planar chain with link lengths `links` (r_1..r_n, each > 0, n >= 2); with `orientation`,
    its task includes the last link's absolute angle (n >= 3 then)."""

    links: FloatArray
    orientation: bool = False

    def __post_init__(self) -> None:
        links = np.asarray(self.links, dtype=float)
        if links.ndim != 1 or links.size < 2:
            raise ModelError(f"links: need at least two link lengths, got {links.size}")
        if not np.all(np.isfinite(links)) or np.any(links <= 0):
            raise ModelError(f"links: every length must be finite and > 0, got {links.tolist()}")
        if self.orientation and links.size < 3:
            raise ModelError(f"orientation: a tip position and orientation need at least three links, got {links.size}")
        object.__setattr__(self, "links", frozen(links))

    @property
    def m(self) -> int:
        """Task dimension: 2 (tip position) or 3 (tip position and orientation)."""
        return 3 if self.orientation else 2

    @property
    def redundancy(self) -> int:
        """n - m, the dimension of the self-motion."""
        return self.n - self.m

    @property
    def task_scale(self) -> FloatArray:
        """Scale of each task row: the reach for position [length], 1 for orientation [rad]."""
        return np.array([self.reach] * 2 + [1.0] * (self.m - 2))

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.links.size)

    @property
    def reach(self) -> float:
        """Outer radius of the workspace, r_1 + ... + r_n."""
        return float(self.links.sum())

    @property
    def dimension(self) -> int:
        """The plane: 2."""
        return 2

    @property
    def angular_task(self) -> bool:
        """Whether the task has an angle row (one that wraps): with `orientation`."""
        return self.orientation

    @property
    def link_lengths(self) -> FloatArray:
        """r_1 .. r_n."""
        return self.links

    def joint_positions(self, theta: FloatArray) -> FloatArray:
        return joint_positions(self, theta)

    def task_value(self, theta: FloatArray) -> FloatArray:
        return task_value(self, theta)

    def task_difference(self, value: FloatArray, target: FloatArray) -> FloatArray:
        return task_difference(self, value, target)

    def task_error(self, value: FloatArray, target: FloatArray) -> FloatArray:
        return task_error(self, value, target)

    # Kinematics hooks (model.ChainModel): the closed forms share the levers p_n - p_{k-1}.
    def positions_of(self, kin: Cache) -> FloatArray:
        return joint_positions(self, kin.theta)

    def tip_of(self, kin: Cache) -> FloatArray:
        if not self.orientation:
            return kin.position
        return np.concatenate([kin.position, kin.theta.sum(axis=-1)[..., None]], axis=-1)

    def _lever(self, kin: Cache) -> FloatArray:
        return kin.memo("lever", lambda: kin.positions[..., -1:, :] - kin.positions[..., :-1, :])

    def jacobian_of(self, kin: Cache) -> FloatArray:
        return with_orientation_rows(self, np.swapaxes(rotate90(self._lever(kin)), -1, -2), 1)

    def hessian_of(self, kin: Cache) -> FloatArray:
        return with_orientation_rows(self, hessian_from_lever(self._lever(kin)), 2)

    def third_of(self, kin: Cache, position_only: bool = False) -> FloatArray:
        third = third_from_lever(self._lever(kin))
        return third if position_only else with_orientation_rows(self, third, 3)

    def _levers_to(self, kin: Cache, links: tuple[int, ...], q: FloatArray) -> FloatArray:
        """d_l = q - p_l for the joints l before each point's link, else 0: (..., L, S, n, 2); made
        once per batch and points (motion and curvature share it)."""

        def make() -> FloatArray:
            d = q[..., None, :] - kin.positions[..., None, None, : self.n, :]
            d *= moved_by(self.n, links)[:, None, :, None]
            return d

        return held_for(kin, f"levers {links}", q, make)

    def point_motion(self, kin: Cache, links: tuple[int, ...], q: FloatArray) -> FloatArray:
        """model.ChainModel.point_motion: joint l turns q about p_l when it comes before q's link
        (l < k), so dq/dtheta_l = R d_l, d_l = q - p_l; else 0."""
        d = self._levers_to(kin, links, q)
        out = np.empty(d.shape[:-2] + (2, self.n))  # (..., L, S, 2, n)
        np.negative(d[..., 1], out=out[..., 0, :])
        out[..., 1, :] = d[..., 0]
        return out

    def point_curvature(self, kin: Cache, links: tuple[int, ...], q: FloatArray, u: FloatArray) -> FloatArray:
        """model.ChainModel.point_curvature: d2q/dtheta_l dtheta_m = -d_max(l,m) (R^2 = -1), so the
        sum is -E_max(l,m) with E_l = sum u . d_l."""
        d = self._levers_to(kin, links, q)
        E = np.sum(u[..., None, 0] * d[..., 0] + u[..., None, 1] * d[..., 1], axis=(-2, -3))  # (..., n)
        return -E[..., max_index(self.n, 2)]

    @property
    def core(self) -> float:
        """Radius of the unreachable disk around the base: max(0, 2 max r_i - sum r_i)."""
        return float(max(0.0, 2.0 * self.links.max() - self.links.sum()))

    def description(self) -> dict[str, Any]:
        """model.ChainModel.description: the link lengths."""
        return {"links": self.links.tolist()}

    @functools.cached_property
    def frame_tree(self) -> tuple[TreeFrame, ...]:
        """world -> base -> link1 -> ... -> linkn -> tip: link k turns about z at r_{k-1} along x
        of link k-1, the tip r_n along x of link n (tree.py)."""
        z = np.array([0.0, 0.0, 1.0])
        out = [TreeFrame("base", WORLD, 0, np.eye(4))]
        offsets = [0.0, *self.links.tolist()]
        for k in range(1, self.n + 1):
            parent = "base" if k == 1 else f"link{k - 1}"
            out.append(TreeFrame(f"link{k}", parent, k, _along_x(offsets[k - 1]), z, joint_name=f"joint{k}"))
        out.append(TreeFrame("tip", f"link{self.n}", 0, _along_x(offsets[-1]), joint_name="tip_joint", tip=True))
        return tuple(out)


def _along_x(length: float) -> FloatArray:
    out = np.eye(4)
    out[0, 3] = length
    return out


def joint_positions(chain: Chain, theta: FloatArray) -> FloatArray:
    """Positions p_0 (the base) .. p_n (the tip), shape (..., n + 1, 2)."""
    theta = np.asarray(theta, dtype=float)
    positions = np.zeros(theta.shape[:-1] + (chain.n + 1, 2))
    phi = theta[..., 0].copy()
    for k in range(chain.n):  # a loop over joints: cumsum over a short axis is slower
        if k:
            phi += theta[..., k]
        positions[..., k + 1, 0] = positions[..., k, 0] + chain.links[k] * np.cos(phi)
        positions[..., k + 1, 1] = positions[..., k, 1] + chain.links[k] * np.sin(phi)
    return positions


def fk(chain: Chain, theta: FloatArray) -> FloatArray:
    """Tip position f(theta), shape (..., 2)."""
    return joint_positions(chain, theta)[..., -1, :]


def task_value(chain: Chain, theta: FloatArray) -> FloatArray:
    """The task vector: the tip, and with orientation the last link's angle, shape (..., m)."""
    tip = fk(chain, theta)
    if not chain.orientation:
        return tip
    return np.concatenate([tip, np.sum(np.asarray(theta, dtype=float), axis=-1)[..., None]], axis=-1)


def task_difference(chain: Chain, value: FloatArray, target: FloatArray) -> FloatArray:
    """task - target, the orientation's difference wrapped to (-pi, pi]: joints that differ by whole
    turns are one configuration, so their orientations are one angle (found by the hunt: a start
    wrapped joint by joint was 2 pi off its orientation)."""
    difference = np.asarray(value, dtype=float) - target
    if chain.orientation:
        difference = np.array(difference, copy=True)
        difference[..., 2] = wrap(difference[..., 2])
    return difference


def task_error(chain: Chain, tip: FloatArray, target: FloatArray) -> FloatArray:
    """|task - target| in lengths: an orientation error of e rad counts as e * reach (the arc the
    reach sweeps), so one tolerance relative to the reach bounds position and orientation alike."""
    difference = task_difference(chain, tip, target)
    if chain.orientation:
        difference = difference * np.array([1.0, 1.0, chain.reach])
    return np.asarray(np.linalg.norm(difference, axis=-1), dtype=float)


def with_orientation_rows(chain: Chain, position: FloatArray, order: int) -> FloatArray:
    """A position derivative (..., 2, n, ...) with the orientation row appended when the task has
    one: ones for the Jacobian (order 1), zeros for higher orders."""
    if not chain.orientation:
        return position
    row = np.ones if order == 1 else np.zeros
    return np.concatenate(
        [position, row(position.shape[: -1 - order] + (1,) + position.shape[-order:])], axis=-1 - order
    )


def rotate90(v: FloatArray) -> FloatArray:
    """R v, the rotation of (..., 2) vectors by +90 degrees."""
    out = np.empty(v.shape)
    out[..., 0], out[..., 1] = -v[..., 1], v[..., 0]
    return out


def tip_lever(chain: Chain, theta: FloatArray) -> FloatArray:
    """p_n - p_{k-1} for k = 1..n: the lever from joint k to the tip, shape (..., n, 2)."""
    p = joint_positions(chain, theta)
    return p[..., -1:, :] - p[..., :-1, :]


def jacobian(chain: Chain, theta: FloatArray) -> FloatArray:
    """Task Jacobian: df/dtheta (eq. 3.1), with the orientation row when the task has it, (..., m, n)."""
    return with_orientation_rows(chain, np.swapaxes(rotate90(tip_lever(chain, theta)), -1, -2), 1)


@functools.lru_cache(maxsize=64)
def max_index(n: int, order: int) -> NDArray[np.int_]:
    grids = np.meshgrid(*([np.arange(n)] * order), indexing="ij")
    index = np.maximum.reduce(grids)
    index.flags.writeable = False
    return index


def hessian_from_lever(lever: FloatArray) -> FloatArray:
    """d2f_a / dtheta_k dtheta_l = -(p_n - p_{max(k,l)-1})_a from the levers (..., n, 2)."""
    n = lever.shape[-2]
    if n > 4:  # fancy indexing beats n^2 slice assignments beyond a few links
        return np.moveaxis(-lever[..., max_index(n, 2), :], -1, -3)
    out = np.empty(lever.shape[:-2] + (2, n, n))
    for k in range(n):  # element loops beat fancy indexing on many tiny arrays
        for q in range(n):
            m = max(k, q)
            out[..., 0, k, q] = -lever[..., m, 0]
            out[..., 1, k, q] = -lever[..., m, 1]
    return out


def hessian(chain: Chain, theta: FloatArray) -> FloatArray:
    """Second derivatives of the task, d2f_a / dtheta_k dtheta_l, shape (..., m, n, n)."""
    return with_orientation_rows(chain, hessian_from_lever(tip_lever(chain, theta)), 2)


def third_from_lever(lever: FloatArray) -> FloatArray:
    """d3f_a / dtheta_k dtheta_l dtheta_q of the tip position from the levers, (..., 2, n, n, n)."""
    picked = -rotate90(lever[..., max_index(lever.shape[-2], 3), :])  # R^3 = -R
    return np.moveaxis(picked, -1, -4)


def third_derivative(chain: Chain, theta: FloatArray) -> FloatArray:
    """Third derivatives of the task, d3f_a / dtheta_k dtheta_l dtheta_q, shape (..., m, n, n, n)."""
    return with_orientation_rows(chain, third_from_lever(tip_lever(chain, theta)), 3)


def planar_only(chain: ChainModel, what: str) -> Chain:
    """`chain` as a planar Chain, or a ModelError saying that `what` works for planar chains only."""
    if not isinstance(chain, Chain):
        raise ModelError(f"{what}: works for planar chains (mechanism.links) only")
    return chain
