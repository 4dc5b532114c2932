"""The chain interface: what every numerics module may ask of a chain, planar or spatial.

A chain maps joint values theta (..., n) [rad, or length for a prismatic joint] to a task vector
x = f(theta) (..., m): the tip position (the first `dimension` rows) and, when the task has one,
an orientation. Everything above `kinematics/` asks these questions only, through a `Kinematics`
(cache.py), which computes each part once per configuration batch:

    positions  p_0 .. p_n, shape (..., n + 1, dimension): the points that bound the links
               (p_{k-1} to p_k is link k; p_n is the tip), what clearance is measured from
    tip        the task vector, (..., m)
    J, H, T    dx/dtheta (..., m, n) and its derivatives dJ[a, k]/dtheta_l (..., m, n, n) and
               d2J[a, k]/dtheta_l dtheta_q (..., m, n, n, n)

Two implementations fill it: `chain.Chain` (planar, closed forms) and `spatial.SpatialChain`
(product of exponentials from a URDF). `tests/kinematics/test_model.py` runs the same checks
(finite differences, shapes, the planner on a line) over both kinds.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from xjac.arrays import FloatArray
from xjac.kinematics.tree import TreeFrame


class Cache(Protocol):
    """What a chain's hooks may use of the Kinematics that calls them (cache.Kinematics is one)."""

    theta: FloatArray

    def memo(self, key: str, make: Callable[[], FloatArray]) -> FloatArray: ...

    @property
    def positions(self) -> FloatArray: ...

    @property
    def position(self) -> FloatArray: ...

    @property
    def J(self) -> FloatArray: ...

    @property
    def H(self) -> FloatArray: ...


class ChainModel(Protocol):
    """A serial chain as the planner sees it."""

    @property
    def n(self) -> int:
        """Number of joints."""
        ...

    @property
    def m(self) -> int:
        """Task dimension (rows of J)."""
        ...

    @property
    def dimension(self) -> int:
        """Dimension of the space the links move in: 2 (planar) or 3 (spatial)."""
        ...

    @property
    def redundancy(self) -> int:
        """n - m, the dimension of the self-motion."""
        ...

    @property
    def angular_task(self) -> bool:
        """Whether a task row is an angle that wraps (task_difference wraps it)."""
        ...

    @property
    def reach(self) -> float:
        """An upper bound on the tip's distance from the first joint [length]."""
        ...

    @property
    def task_scale(self) -> FloatArray:
        """Scale of each task row: the reach for position rows, 1 for orientation rows, (m,)."""
        ...

    @property
    def link_lengths(self) -> FloatArray:
        """|p_k - p_{k-1}| for k = 1..n, constant over theta, (n,)."""
        ...

    def joint_positions(self, theta: FloatArray) -> FloatArray:
        """p_0 .. p_n, shape (..., n + 1, dimension)."""
        ...

    def description(self) -> dict[str, Any]:
        """The report's mechanism (JSON types): a planar chain's link lengths; a URDF arm's joint
        names and link lengths."""
        ...

    @property
    def frame_tree(self) -> tuple[TreeFrame, ...]:
        """Every link of the robot, fixed or moving, with its parent and the joint that moves it
        (tree.py), parents first: what every frame writer reads."""
        ...

    def task_value(self, theta: FloatArray) -> FloatArray:
        """The task vector x = f(theta), shape (..., m)."""
        ...

    def task_difference(self, value: FloatArray, target: FloatArray) -> FloatArray:
        """value - target in the task's own coordinates (angles wrapped), shape (..., m)."""
        ...

    def task_error(self, value: FloatArray, target: FloatArray) -> FloatArray:
        """|value - target| in lengths (orientation rows weighted by the reach), shape (...)."""
        ...

    # The hooks a Kinematics calls, each at most once per batch (the chain may keep its
    # intermediates in kin.memo).
    def positions_of(self, kin: Cache) -> FloatArray: ...

    def tip_of(self, kin: Cache) -> FloatArray: ...

    def jacobian_of(self, kin: Cache) -> FloatArray: ...

    def hessian_of(self, kin: Cache) -> FloatArray: ...

    def third_of(self, kin: Cache, position_only: bool = False) -> FloatArray: ...

    def point_motion(self, kin: Cache, links: tuple[int, ...], q: FloatArray) -> FloatArray:
        """How points q (..., L, S, dimension) carried by links `links` (1-based; a point of link k
        moves with joints 1..k) move: dq/dtheta (..., L, S, dimension, n), zero past each point's
        link (obstacle clearance's nodes)."""
        ...

    def point_curvature(self, kin: Cache, links: tuple[int, ...], q: FloatArray, u: FloatArray) -> FloatArray:
        """sum over the points and coordinates c of u_c d2q_c / dtheta_l dtheta_m, (..., n, n), for
        weights u shaped as q: the second derivatives of points_motion's points, contracted."""
        ...


@functools.lru_cache(maxsize=64)
def moved_by(n: int, links: tuple[int, ...]) -> NDArray[np.bool_]:
    """(L, n): whether joint l (0-based) moves the points of link k (1-based) in `links`: l < k
    (read-only, made once per chain size and links)."""
    found = np.arange(n)[None, :] < np.array(links)[:, None]
    found.flags.writeable = False
    return found


def held_for(kin: Cache, key: str, points: FloatArray, make: Callable[[], FloatArray]) -> FloatArray:
    """kin.memo of a value made from the array `points` (the same object): the points are kept in
    the cache beside it, so no other array can take their id while the value is cached."""
    name = f"{key} {id(points)}"
    kin.memo(name + " points", lambda: points)
    return kin.memo(name, make)


def joint_names(chain: ChainModel) -> tuple[str, ...]:
    """The joints' names as /joint_states gives them: a URDF chain's own, else joint1..jointn."""
    names = tuple(getattr(chain, "names", ()) or ())
    return names if len(names) == chain.n else tuple(f"joint{k + 1}" for k in range(chain.n))


def joint_name(chain: ChainModel, k: int) -> str:
    """Joint k's (1-based) own name where the chain has one (a URDF's), else ''."""
    names = tuple(getattr(chain, "names", ()) or ())
    name = names[k - 1] if len(names) == chain.n else ""
    return "" if name == f"joint{k}" else name


def joint_label(chain: ChainModel, k: int) -> str:
    """How messages name joint k (1-based): `joint 2 (panda_joint2)` for a URDF's, `joint 2` else."""
    name = joint_name(chain, k)
    return f"joint {k} ({name})" if name else f"joint {k}"
