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
from functools import cached_property
from typing import Any

import numpy as np

from xjac.arrays import FloatArray, frozen
from xjac.errors import ModelError
from xjac.kinematics.model import Cache, held_for, moved_by
from xjac.kinematics.rotations import quaternions, rotation
from xjac.kinematics.tree import WORLD, TreeFrame

FRAMES = ("position", "pose", "axis")
#: An axis task keeps its tool direction within this angle of its chart's pole [rad]: the two
#: direction rows are the direction's coordinates b1.d, b2.d in a fixed world basis (b1, b2, b3),
#: which lose rank at 90 degrees from b3 (their conditioning there is cos of the angle)
AXIS_CHART_LIMIT = np.radians(80.0)


def rotation_vector(R: FloatArray) -> FloatArray:
    """The SO(3) log map: the rotation vector (axis times angle, angle in [0, pi]) of rotation
    matrices (..., 3, 3), shape (..., 3); smooth except at angle pi, where the axis's sign is free."""
    q = quaternions(R)
    return quaternion_vector(q[..., :3], q[..., 3])


def quaternion_vector(vector: FloatArray, w: FloatArray) -> FloatArray:
    """The rotation vector of unit quaternions with vector parts (..., 3) and scalar parts (...,),
    taken with w >= 0 (angle in [0, pi]), shape (..., 3)."""
    flip = np.where(w < 0, -1.0, 1.0)
    vector, w = vector * flip[..., None], w * flip
    norm = np.sqrt(np.sum(vector * vector, axis=-1))
    angle = 2.0 * np.arctan2(norm, w)
    # angle / sin(angle / 2) -> 2 as the angle -> 0: the series keeps full precision there
    factor = np.where(norm > 1e-8, angle / np.maximum(norm, 1e-300), 2.0 + norm * norm / 3.0)
    return vector * factor[..., None]


def rotation_matrix(v: FloatArray) -> FloatArray:
    """The SO(3) exponential of rotation vectors (..., 3), shape (..., 3, 3) (Rodrigues)."""
    v = np.asarray(v, dtype=float)
    angle = np.sqrt(np.sum(v * v, axis=-1))
    small = angle < 1e-8
    a = np.where(small, 1.0 - angle * angle / 6.0, np.sin(angle) / np.where(small, 1.0, angle))
    b = np.where(small, 0.5 - angle * angle / 24.0, (1.0 - np.cos(angle)) / np.where(small, 1.0, angle * angle))
    K = np.zeros(v.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b over the last axis (3), broadcast (written out: np.cross is slow on tiny vectors)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


@dataclass(frozen=True, eq=False)
class NamedFrame:
    """A frame of the chain as the URDF names it: `offset` (4, 4) from the frame of link `after`
    (0: the base; k: link k's frame, at joint k after its motion)."""

    name: str
    after: int
    offset: FloatArray
    joint: str = ""  # the URDF joint whose child this link is ('' : the root)


@dataclass(frozen=True, eq=False)
class StaticFrame:
    """A link of the robot off the chain (a gripper's finger, a sensor, a link past the tip): fixed
    at `offset` (4, 4) from link `parent`, its joint (if it moves) held at zero."""

    parent: str
    name: str
    offset: FloatArray
    joint: str = ""  # the URDF joint whose child this link is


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
    frame: str = "position"  # the task: the tip's position (m = 3), a tool axis (m = 5) or its pose (m = 6)
    link_radius: FloatArray | None = None  # (n,) each link's capsule radius [length]; None: 0
    #: the URDF's links from base to tip in order (fixed ones included), as /tf names them; empty:
    #: base, link1..linkn, tip
    frames_named: tuple[NamedFrame, ...] = ()
    #: frame axis: the tool axis a in the tip frame (unit), and the chart (3, 3): rows b1, b2, b3 of a
    #: world basis; the direction d = R a has task coordinates (b1.d, b2.d), the spin about d free
    tool_axis: FloatArray | None = None
    chart: FloatArray | None = None
    #: the URDF's other links under the base, parents first (published on /tf_static)
    frames_off_chain: tuple[StaticFrame, ...] = ()
    #: (n,) the URDF's <limit velocity> of each moving joint [rad/s, m/s]; inf: none given
    speed_limits: FloatArray | None = None
    #: (link name, its <inertial> element as the URDF gives it) for the links of frames_named
    inertials: tuple[tuple[str, str], ...] = ()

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
        radius = np.zeros(n) if self.link_radius is None else np.broadcast_to(np.asarray(self.link_radius, float), n)
        if not (np.all(np.isfinite(radius)) and np.all(radius >= 0)):
            raise ModelError("mechanism.link_radius: every radius must be finite and >= 0")
        object.__setattr__(self, "link_radius", frozen(radius))
        if self.frame not in FRAMES:
            raise ModelError(f"path.frame: {self.frame!r} is not one of {', '.join(FRAMES)}")
        if self.frame == "axis":
            tool = np.asarray(self.tool_axis if self.tool_axis is not None else (0.0, 0.0, 1.0), dtype=float)
            if tool.shape != (3,) or not np.all(np.isfinite(tool)) or not np.linalg.norm(tool) > 1e-9:
                raise ModelError("path.axis: the tool axis must be a finite non-zero 3-vector")
            chart = np.asarray(self.chart if self.chart is not None else np.eye(3), dtype=float)
            if chart.shape != (3, 3) or not np.allclose(chart @ chart.T, np.eye(3), atol=1e-9):
                raise ModelError("path.axis: the direction chart must be an orthonormal basis")
            object.__setattr__(self, "tool_axis", frozen(tool / np.linalg.norm(tool)))
            object.__setattr__(self, "chart", frozen(chart))

    @property
    def n(self) -> int:
        return int(self.axes.shape[0])

    @property
    def named_frames(self) -> tuple[NamedFrame, ...]:
        """The frames /tf publishes, base first, each after the one before it: the URDF's links on
        the path (every moving joint's child link right after its parent), or base, link1..n, tip."""
        if self.frames_named:
            return self.frames_named
        eye = np.eye(4)
        return (
            NamedFrame("base", 0, eye),
            *(NamedFrame(f"link{k + 1}", k + 1, eye) for k in range(self.n)),
            NamedFrame("tip", self.n, self.tip),
        )

    def description(self) -> dict[str, Any]:
        """model.ChainModel.description: the joints' names and the link lengths at theta = 0."""
        return {"joints": list(self.names), "link_lengths": self.link_lengths.tolist()}

    @cached_property
    def frame_tree(self) -> tuple[TreeFrame, ...]:
        """Every link of the URDF (tree.py): world -> the root (none when the root is called world),
        the path from base to tip (a moving joint's child at P^-1 O_k from the link before it, P
        that link's fixed offset from its moving frame), then the links off the chain."""
        frames = self.named_frames
        inertials = dict(self.inertials)
        root = frames[0].name
        out = [] if root == WORLD else [TreeFrame(root, WORLD, 0, np.eye(4), inertial=inertials.get(root, ""))]
        for before, here in zip(frames[:-1], frames[1:], strict=True):
            inverse = np.linalg.inv(before.offset)
            inertial = inertials.get(here.name, "")
            tip = here is frames[-1]
            if here.after == before.after:
                out.append(
                    TreeFrame(
                        here.name,
                        before.name,
                        0,
                        inverse @ here.offset,
                        joint_name=here.joint,
                        inertial=inertial,
                        tip=tip,
                    )
                )
            else:  # the moving joint here.after: its child link (offset I by construction)
                k = here.after
                out.append(
                    TreeFrame(
                        here.name,
                        before.name,
                        k,
                        inverse @ self.origins[k - 1],
                        self.axes[k - 1],
                        self.prismatic[k - 1],
                        self.names[k - 1],
                        inertial,
                        tip,
                    )
                )
        out += [TreeFrame(f.name, f.parent, 0, f.offset, joint_name=f.joint) for f in self.frames_off_chain]
        return tuple(out)

    @property
    def m(self) -> int:
        """Task rows: 3 (the tip's position), 5 (and its tool axis's direction) or 6 (and its orientation)."""
        return {"position": 3, "axis": 5, "pose": 6}[self.frame]

    @property
    def dimension(self) -> int:
        return 3

    @property
    def angular_task(self) -> bool:
        return False

    @property
    def redundancy(self) -> int:
        return self.n - self.m

    @cached_property
    def link_lengths(self) -> FloatArray:
        """|p_k - p_{k-1}| at theta = 0 (constant for revolute joints), (n,); computed once (the
        plan's scaled residuals ask for the reach thousands of times)."""
        p = self.joint_positions(np.zeros(self.n))
        return frozen(np.linalg.norm(np.diff(p, axis=0), axis=-1))

    @cached_property
    def reach(self) -> float:
        """The sum of the link lengths and the prismatic joints' travel: no tip gets farther from
        the first joint. Never below a small positive floor (a chain of coincident joints)."""
        return float(max(self.link_lengths.sum() + self.slide_bound * sum(self.prismatic), 1e-9))

    @cached_property
    def task_scale(self) -> FloatArray:
        """The reach for position rows [length], 1 for orientation rows [rad] (read-only)."""
        return frozen(np.array([self.reach] * 3 + [1.0] * (self.m - 3)))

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
        """The tip position, and with a pose its rotation vector (the SO(3) log of its frame), (..., m)."""
        frame = self.frames(theta)[2]
        return self._task(frame[..., :3, 3], frame[..., :3, :3])

    def _task(self, position: FloatArray, rotation: FloatArray) -> FloatArray:
        if self.frame == "position":
            return position
        if self.frame == "axis":
            direction = rotation @ self._tool
            return np.concatenate([position, direction @ self._chart[:2].T], axis=-1)
        return np.concatenate([position, rotation_vector(rotation)], axis=-1)

    @property
    def _tool(self) -> FloatArray:
        assert self.tool_axis is not None
        return self.tool_axis

    @property
    def _chart(self) -> FloatArray:
        assert self.chart is not None
        return self.chart

    def direction(self, value: FloatArray) -> FloatArray:
        """The world direction (..., 3) of an axis task's values (..., 5): d = x b1 + y b2 + z b3 with
        z = sqrt(1 - x^2 - y^2) (the chart's hemisphere about b3)."""
        xy = np.asarray(value, dtype=float)[..., 3:5]
        z = np.sqrt(np.maximum(1.0 - np.sum(xy * xy, axis=-1), 0.0))
        return np.asarray(xy @ self._chart[:2] + z[..., None] * self._chart[2], dtype=float)

    def task_difference(self, value: FloatArray, target: FloatArray) -> FloatArray:
        """value - target: positions subtracted, orientations by log(R_value R_target^T) (the world-
        frame rotation from target to value, whose rate is the angular velocity J's rows give)."""
        value, target = np.asarray(value, dtype=float), np.asarray(target, dtype=float)
        if self.frame in ("position", "axis"):  # an axis task's direction rows are chart coordinates
            return value - target
        turn = rotation_matrix(value[..., 3:]) @ np.swapaxes(rotation_matrix(target[..., 3:]), -1, -2)
        return np.concatenate([value[..., :3] - target[..., :3], rotation_vector(turn)], axis=-1)

    def task_error(self, value: FloatArray, target: FloatArray) -> FloatArray:
        """|value - target| in lengths: an orientation error of e rad counts as e * reach."""
        difference = self.task_difference(value, target)
        if self.frame == "pose":
            difference = difference * np.array([1.0] * 3 + [self.reach] * 3)
        if self.frame == "axis":  # the angle between the two directions, times the reach
            cosine = np.clip(np.sum(self.direction(value) * self.direction(target), axis=-1), -1.0, 1.0)
            chord = np.linalg.norm(self.direction(value) - self.direction(target), axis=-1)
            angle = np.where(cosine > 0.9, 2.0 * np.arcsin(np.minimum(0.5 * chord, 1.0)), np.arccos(cosine))
            position = np.linalg.norm(difference[..., :3], axis=-1)
            return np.asarray(np.hypot(position, self.reach * angle), dtype=float)
        return np.asarray(np.linalg.norm(difference, axis=-1), dtype=float)

    # Kinematics hooks (model.ChainModel): one pass over the joints serves q, w and the tip.
    def _packed(self, kin: Cache) -> FloatArray:
        """q_1..q_n, w_1..w_n and the tip in one array (..., 2n + 1, 3), made once per batch."""

        def make() -> FloatArray:
            q, w, frame = self.frames(kin.theta)
            return np.concatenate([q, w, frame[..., None, :3, 3], np.swapaxes(frame[..., :3, :3], -1, -2)], axis=-2)

        return kin.memo("spatial_frames", make)

    def joint_frames(self, kin: Cache) -> tuple[FloatArray, FloatArray]:
        """World joint origins q and axes w of a batch, each (..., n, 3), computed once per batch."""
        packed = self._packed(kin)
        return packed[..., : self.n, :], packed[..., self.n : 2 * self.n, :]

    def _point_turns(self, kin: Cache, links: tuple[int, ...], q: FloatArray) -> FloatArray:
        """w_l x (q - q_l) for the joints l up to each point's link, else 0: (..., L, S, n, 3)."""
        if any(self.prismatic):
            raise ModelError("obstacle clearance: for a chain of revolute joints only (this one slides)")

        def make() -> FloatArray:
            origins, axes = self.joint_frames(kin)  # (..., n, 3)
            lever = q[..., None, :] - origins[..., None, None, :, :]  # (..., L, S, n, 3): q - q_l
            return cross(axes[..., None, None, :, :], lever) * moved_by(self.n, links)[:, None, :, None]

        return held_for(kin, f"turns {links}", q, make)

    def point_motion(self, kin: Cache, links: tuple[int, ...], q: FloatArray) -> FloatArray:
        """model.ChainModel.point_motion for revolute joints: with q_l, w_l joint l's world origin
        and axis, dq/dtheta_l = w_l x (q - q_l) (l up to q's link, else 0). A prismatic joint is
        refused (ModelError)."""
        return np.moveaxis(self._point_turns(kin, links, q), -1, -2)

    def point_curvature(self, kin: Cache, links: tuple[int, ...], q: FloatArray, u: FloatArray) -> FloatArray:
        """model.ChainModel.point_curvature: d2q/dtheta_l dtheta_m = w_a x (w_b x (q - q_b)), a =
        min(l, m), b = max(l, m) (the Jacobi identity, as the tip's dJ/dtheta), so u . d2q =
        w_a . ((w_b x (q - q_b)) x u) and the sum is T[a, b] = w_a . V_b, V_b = sum (dq/dtheta_b x u)."""
        turns = self._point_turns(kin, links, q)  # (..., L, S, n, 3)
        V = np.sum(cross(turns, np.broadcast_to(u[..., None, :], turns.shape)), axis=(-3, -4))  # (..., n, 3)
        axes = self.joint_frames(kin)[1]
        T = axes @ np.swapaxes(V, -1, -2)  # (..., n, n): T[a, b] = w_a . V_b
        idx = np.arange(self.n)
        return T[..., np.minimum.outer(idx, idx), np.maximum.outer(idx, idx)]

    def positions_of(self, kin: Cache) -> FloatArray:
        packed = self._packed(kin)
        n = self.n
        return np.concatenate([packed[..., :n, :], packed[..., 2 * n : 2 * n + 1, :]], axis=-2)

    def tip_of(self, kin: Cache) -> FloatArray:
        if self.frame == "position":
            return kin.position
        rotation = np.swapaxes(self._packed(kin)[..., 2 * self.n + 1 :, :], -1, -2)  # stored transposed
        return self._task(kin.position, rotation)

    def jacobian_of(self, kin: Cache) -> FloatArray:
        q, w = self.joint_frames(kin)
        columns = cross(w, kin.position[..., None, :] - q)  # (..., n, 3)
        for k in range(self.n):
            if self.prismatic[k]:
                columns[..., k, :] = w[..., k, :]
        J = np.swapaxes(columns, -1, -2)
        if self.frame == "position":
            return J
        turning = w * self._revolute()[:, None]  # the angular velocity a joint gives: w_k, or 0 sliding
        if self.frame == "axis":  # d(b_i . d) = (d x b_i) . omega: the rows c_i^T J_angular
            c = self._direction_rows(kin)  # (..., 2, 3)
            return np.concatenate([J, c @ np.swapaxes(turning, -1, -2)], axis=-2)
        return np.concatenate([J, np.swapaxes(turning, -1, -2)], axis=-2)

    def _tool_direction(self, kin: Cache) -> FloatArray:
        """d = R a, the tool axis in the world, (..., 3)."""
        rotation = np.swapaxes(self._packed(kin)[..., 2 * self.n + 1 :, :], -1, -2)
        return np.asarray(rotation @ self._tool, dtype=float)

    def _direction_rows(self, kin: Cache) -> FloatArray:
        """c_i = d x b_i for the chart's b1, b2, (..., 2, 3)."""
        d = self._tool_direction(kin)
        return cross(d[..., None, :], np.broadcast_to(self._chart[:2], d.shape[:-1] + (2, 3)))

    def _revolute(self) -> FloatArray:
        return np.array([0.0 if p else 1.0 for p in self.prismatic])

    def hessian_of(self, kin: Cache) -> FloatArray:
        _, w = self.joint_frames(kin)
        J = np.swapaxes(kin.J, -1, -2)  # (..., n, 3): J_k
        idx = np.arange(self.n)
        a, b = np.minimum.outer(idx, idx), np.maximum.outer(idx, idx)  # (n, n)
        H = cross(w[..., a, :], J[..., b, :3]) * self._revolute()[a][..., None]  # (..., k, l, 3)
        H = np.moveaxis(H, -1, -3)
        if self.frame == "position":
            return H
        if self.frame == "axis":
            return np.concatenate([H, self._axis_hessian(kin, w)], axis=-3)
        return np.concatenate([H, self._angular_hessian(w)], axis=-3)

    def _axis_hessian(self, kin: Cache, w: FloatArray) -> FloatArray:
        """d J_{i,k} / d theta_l of the direction rows J_ik = c_i . W_k (W_k = r_k w_k, c_i = d x b_i):
        (D_l x b_i) . W_k + c_i . dW_k/dtheta_l, D_l = r_l w_l x d, shape (..., 2, n, n)."""
        d = self._tool_direction(kin)
        r = self._revolute()
        W = w * r[:, None]  # (..., n, 3)
        D = cross(W, d[..., None, :])  # (..., n, 3): dd/dtheta_l
        b = self._chart[:2]  # (2, 3)
        dc = cross(D[..., None, :, :], b[:, None, :])  # (..., 2, l, 3): dc_i/dtheta_l
        c = self._direction_rows(kin)  # (..., 2, 3)
        A = self._angular_hessian(w)  # (..., 3, k, l): dW_k/dtheta_l
        first = np.einsum("...ilx,...kx->...ikl", dc, W)
        second = np.einsum("...ix,...xkl->...ikl", c, A)
        return np.asarray(first + second, dtype=float)

    def _angular_hessian(self, w: FloatArray) -> FloatArray:
        """d w_k / dtheta_l of the angular rows (w_k for a revolute k): w_l x w_k for a revolute l
        before k, else 0, shape (..., 3, n, n) (not symmetric: angular velocity is no gradient)."""
        idx = np.arange(self.n)
        revolute = self._revolute()
        before = (idx[None, :] < idx[:, None]) * revolute[:, None] * revolute[None, :]  # (k, l): l < k
        H = cross(w[..., None, :, :], w[..., :, None, :]) * before[..., None]  # (..., k, l, 3): w_l x w_k
        return np.moveaxis(H, -1, -3)

    def _angular_third(self, w: FloatArray) -> FloatArray:
        """d2 w_k / dtheta_l dtheta_q of the angular rows, shape (..., 3, n, n, n)."""
        idx = np.arange(self.n)
        revolute = self._revolute()
        k, other, q = np.meshgrid(idx, idx, idx, indexing="ij")
        turns = ((other < k) * revolute[k] * revolute[other])[..., None]
        # d(w_l x w_k)/dtheta_q = (dw_l/dq) x w_k + w_l x (dw_k/dq), dw_j/dq = w_q x w_j for q < j
        dw_l = cross(w[..., q, :], w[..., other, :]) * ((q < other) * revolute[q])[..., None]
        dw_k = cross(w[..., q, :], w[..., k, :]) * ((q < k) * revolute[q])[..., None]
        T = turns * (cross(dw_l, w[..., k, :]) + cross(w[..., other, :], dw_k))
        return np.moveaxis(T, -1, -4)

    def third_of(self, kin: Cache, position_only: bool = False) -> FloatArray:
        _, w = self.joint_frames(kin)
        J = np.swapaxes(kin.J[..., :3, :], -1, -2)  # (..., n, 3): the position columns
        H = np.moveaxis(kin.H[..., :3, :, :], -3, -1)  # (..., k, l, 3): dJ_k / dtheta_l
        idx = np.arange(self.n)
        k, other, q = np.meshgrid(idx, idx, idx, indexing="ij")
        a, b = np.minimum(k, other), np.maximum(k, other)
        revolute = self._revolute()
        turns = ((q < a) * revolute[q] * revolute[a])[..., None]  # (n, n, n, 1)
        dw = cross(w[..., q, :], w[..., a, :])  # d w_a / d theta_q where it turns
        T = turns * cross(dw, J[..., b, :]) + revolute[a][..., None] * cross(w[..., a, :], H[..., b, q, :])
        T = np.moveaxis(T, -1, -4)
        if self.frame == "position" or position_only:
            return T
        if self.frame == "axis":
            return np.concatenate([T, self._axis_third(kin, w)], axis=-4)
        return np.concatenate([T, self._angular_third(w)], axis=-4)

    def _axis_third(self, kin: Cache, w: FloatArray) -> FloatArray:
        """d2 J_{i,k} / d theta_l d theta_q of the direction rows, shape (..., 2, n, n, n):
        (d2c_i/dl dq) . W_k + (dc_i/dl) . dW_k/dq + (dc_i/dq) . dW_k/dl + c_i . d2W_k/dl dq, with
        dc_i/dl = D_l x b_i, d2c_i/dl dq = D_lq x b_i, D_lq = r_l (dw_l/dq x d + w_l x D_q)."""
        d = self._tool_direction(kin)
        r = self._revolute()
        n = self.n
        W = w * r[:, None]
        D = cross(W, d[..., None, :])  # (..., l, 3)
        idx = np.arange(n)
        before = ((idx[None, :] < idx[:, None]) * r[None, :])[..., None]  # (l, q, 1): q before l, turning
        dw = cross(w[..., None, :, :], w[..., :, None, :]) * before  # (..., l, q, 3): dw_l/dq = w_q x w_l
        DD = r[:, None, None] * (cross(dw, d[..., None, None, :]) + cross(w[..., :, None, :], D[..., None, :, :]))
        b = self._chart[:2]
        dc = cross(D[..., None, :, :], b[:, None, :])  # (..., 2, l, 3)
        ddc = cross(DD[..., None, :, :, :], b[:, None, None, :])  # (..., 2, l, q, 3)
        c = self._direction_rows(kin)
        A = self._angular_hessian(w)  # (..., 3, k, l)
        A3 = self._angular_third(w)  # (..., 3, k, l, q)
        T = np.einsum("...ilqx,...kx->...iklq", ddc, W)
        T = T + np.einsum("...ilx,...xkq->...iklq", dc, A)
        T = T + np.einsum("...iqx,...xkl->...iklq", dc, A)
        T = T + np.einsum("...ix,...xklq->...iklq", c, A3)
        return np.asarray(T, dtype=float)
