"""The critical curves of a constraint, traced by continuation: where J_e is singular on G = 0
(Definition 3.1), as polylines in joint space and in the workspace: for the three-bar with one
constraint equation, and for a four-link chain with two.

On the surface G = 0 (two-dimensional in the n joints), det J_e = 0 is a curve: the common zeros
of H(theta) = [G(theta) / s; det J_e(theta)] (n - 1 equations; J_e row-scaled, scale.py). Seeds from a fixed grid of
joint configurations are put on it by minimum-norm Newton, and each is followed both ways by
pseudo-arclength continuation (predictor along the null vector of DH, Newton corrector on
[H; t . (theta - anchor) - h]) until it closes on itself, leaves the joint box or stops converging.
Each point is labelled with its sheet (Figure 5's labels, sheets.py) and its kind: kinematic where
sigma_min(J) vanishes with it (J itself singular: the links in line), algorithmic elsewhere. The
workspace curve is the tips of the points; the preimage counts just either side of it (atlas.py)
say what crossing it does to the number of configurations.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray, wrap
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.linalg import determinant, sigma_min_J
from xjac.redundancy.constraints import Constraint, extended_jacobian
from xjac.redundancy.scale import cached_row_scale
from xjac.section4.atlas import supported
from xjac.section4.budget import spend
from xjac.section4.sheets import sheet_label

STEP = 0.02  # [rad] arclength per continuation step in joint space
MAX_STEPS = 4000  # per direction: a curve longer than 80 rad is cut there
TOLERANCE = 1e-11  # on max |H|
SEEDS = 6  # per joint axis: SEEDS**3 seed configurations
KINEMATIC = 1e-6  # relative sigma_min(J) below which a point is a kinematic singularity


@dataclass(frozen=True, eq=False)
class CriticalCurve:
    """One traced curve: joints (k, n), tips (k, 2), and per point its sheet and kind."""

    joints: FloatArray
    tips: FloatArray
    sheets: tuple[str, ...]
    kinds: tuple[str, ...]  # per point: algorithmic | kinematic
    closed: bool
    #: per point, Figure 5's labels of G = 0 just either side of the curve (a fold lies on a boundary
    #: between sheets: its own label is the one of the boundary's side round-off picks)
    either_side: tuple[tuple[str, str], ...] = ()

    @property
    def kind(self) -> str:
        """algorithmic when any point is (a curve is kinematic only if all of it is)."""
        return "algorithmic" if "algorithmic" in self.kinds else "kinematic"

    def distance(self, point: FloatArray) -> float:
        """Workspace distance from `point` to the polyline of tips."""
        a, b = self.tips[:-1], self.tips[1:]
        if self.closed:
            a, b = self.tips, np.roll(self.tips, -1, axis=0)
        ab = b - a
        s = np.clip(np.sum((point - a) * ab, axis=-1) / np.maximum(np.sum(ab * ab, axis=-1), 1e-300), 0.0, 1.0)
        return float(np.min(np.linalg.norm(a + s[:, None] * ab - point, axis=-1)))

    def sides(self, counts: Callable[[FloatArray], FloatArray], offset: float) -> tuple[float, float] | None:
        """Preimage counts just either side of the workspace curve at its point farthest from where
        the tip stands still (normal offset `offset`), or None where the tip never moves along it."""
        step = np.roll(self.tips, -1, axis=0) - np.roll(self.tips, 1, axis=0)
        speed = np.linalg.norm(step, axis=-1)
        k = int(np.argmax(speed))
        if speed[k] < 1e-9:
            return None
        normal = np.array([-step[k, 1], step[k, 0]]) / speed[k]
        left, right = counts(np.array([self.tips[k] + offset * normal, self.tips[k] - offset * normal]))
        return float(left), float(right)


def _residual(chain: Chain, constraint: Constraint, theta: FloatArray) -> FloatArray:
    """H (k, n - 1): G / s and det of the row-scaled J_e, for configurations (k, n)."""
    kin = Kinematics(chain, theta)
    scale = cached_row_scale(chain, constraint)
    G = constraint.value(kin) / scale[2:]
    return np.concatenate([G, determinant(extended_jacobian(constraint, kin) / scale[:, None])[:, None]], axis=-1)


def _jacobian(chain: Chain, constraint: Constraint, theta: FloatArray, h: float = 1e-6) -> FloatArray:
    """DH (k, n - 1, n): the G rows analytic (for an optimality condition at n = 4, the derivative
    with its null-space frame held: the same null space on G = 0), the det J_e row by central
    differences."""
    kin = Kinematics(chain, theta)
    scale = cached_row_scale(chain, constraint)
    n = chain.n
    out = np.empty(theta.shape[:1] + (n - 1, n))
    out[:, :-1, :] = constraint.jacobian(kin) / scale[2:, None]
    for k in range(n):
        step = np.zeros(n)
        step[k] = h
        out[:, -1, k] = (
            _residual(chain, constraint, theta + step)[:, -1] - _residual(chain, constraint, theta - step)[:, -1]
        ) / (2 * h)
    return out


def _onto(
    chain: Chain, constraint: Constraint, theta: FloatArray, iterations: int = 30
) -> tuple[FloatArray, FloatArray]:
    """Minimum-norm Newton from theta (k, 3) onto H = 0; (configurations, max |H|)."""
    theta = np.array(theta, dtype=float)
    for _ in range(iterations):
        H = _residual(chain, constraint, theta)
        D = _jacobian(chain, constraint, theta)
        gram = D @ np.swapaxes(D, -1, -2) + 1e-14 * np.eye(D.shape[-2])
        step = -np.einsum("kij,ki->kj", D, np.linalg.solve(gram, H[..., None])[..., 0])
        size = np.linalg.norm(step, axis=-1, keepdims=True)
        theta = theta + step * np.minimum(1.0, 0.3 / np.maximum(size, 1e-300))
    return theta, np.max(np.abs(_residual(chain, constraint, theta)), axis=-1)


def _tangent(D: FloatArray, previous: FloatArray | None) -> FloatArray:
    """The null vector of DH (n - 1, n): its signed maximal minors (the cross product for n = 3)."""
    n = D.shape[-1]
    t = np.array([(-1) ** k * np.linalg.det(np.delete(D, k, axis=-1)) for k in range(n)])
    t /= max(float(np.linalg.norm(t)), 1e-300)
    if previous is not None and float(t @ previous) < 0:
        t = -t
    return t


def _corrected(
    chain: Chain, constraint: Constraint, guess: FloatArray, anchor: FloatArray, t: FloatArray, h: float
) -> FloatArray | None:
    theta = guess.copy()
    for _ in range(10):
        H = _residual(chain, constraint, theta[None])[0]
        arc = float(t @ (theta - anchor)) - h
        if max(float(np.max(np.abs(H))), abs(arc)) < TOLERANCE:
            return theta
        D = _jacobian(chain, constraint, theta[None])[0]
        system = np.vstack([D, t])
        if abs(float(np.linalg.det(system))) < 1e-14:
            return None
        step = np.linalg.solve(system, -np.append(H, arc))
        if not np.all(np.isfinite(step)) or float(np.max(np.abs(step))) > 0.2:
            return None
        theta = theta + step
    return None


def _follow(chain: Chain, constraint: Constraint, start: FloatArray, direction: float) -> tuple[list[FloatArray], bool]:
    """Points from start along the curve in one direction; (points, closed back onto start)."""
    points = [start]
    previous = direction * _tangent(_jacobian(chain, constraint, start[None])[0], None)
    for step in range(MAX_STEPS):
        if step % 64 == 0:
            spend(step, MAX_STEPS, "tracing critical curves")
        here = points[-1]
        t = _tangent(_jacobian(chain, constraint, here[None])[0], previous)
        found = None
        for h in (STEP, STEP / 4, STEP / 16):
            found = _corrected(chain, constraint, here + h * t, here, t, h)
            if found is not None:
                break
        if found is None:
            return points, False
        points.append(found)
        previous = t
        if step > 10 and float(np.max(np.abs(wrap(found - start)))) < 0.6 * STEP:
            return points, True
    return points, False


def _either_side(
    chain: Chain, constraint: Constraint, joints: FloatArray, offset: float = 1e-4
) -> tuple[tuple[str, str], ...]:
    """The sheet labels a small step off the curve reaches on either side, within G = 0: along the
    surface normal to the curve (the gradient of G crossed with the curve's tangent)."""
    D = _jacobian(chain, constraint, joints)
    tangent = np.stack([_tangent(d, None) for d in D])
    if chain.n == 3:
        across = np.cross(D[:, 0], tangent)
    else:  # within the null space Z of dG (n x 2), the direction normal to the curve
        q = np.linalg.qr(np.swapaxes(D[:, :-1], -1, -2), mode="complete")[0]
        Z = q[:, :, chain.n - 2 :]
        c = np.einsum("kni,kn->ki", Z, tangent)
        across = np.einsum("kni,ki->kn", Z, np.stack([-c[:, 1], c[:, 0]], axis=-1))
    across /= np.maximum(np.linalg.norm(across, axis=-1, keepdims=True), 1e-300)
    return tuple(
        (sheet_label(constraint, theta + offset * a), sheet_label(constraint, theta - offset * a))
        for theta, a in zip(joints, across, strict=True)
    )


def _near(points: FloatArray, theta: FloatArray, distance: float) -> bool:
    return bool(points.size) and float(np.min(np.max(np.abs(wrap(points - theta)), axis=-1))) < distance


def critical_curves(chain: Chain, constraint: Constraint) -> list[CriticalCurve]:
    """Every critical curve the seeds reach (a fixed grid: the same curves on every machine)."""
    supported(chain, constraint)
    n = chain.n
    axis = np.linspace(-np.pi, np.pi, SEEDS, endpoint=False) + np.pi / SEEDS
    seeds = np.stack(np.meshgrid(*([axis] * n), indexing="ij"), axis=-1).reshape(-1, n)
    on, error = _onto(chain, constraint, seeds)
    found: list[CriticalCurve] = []
    traced = np.zeros((0, n))
    for start in wrap(on[error < 1e-9]):
        if _near(traced, start, 3 * STEP):
            continue
        ahead, closed = _follow(chain, constraint, start, 1.0)
        if closed:
            joints = np.array(ahead[:-1])
        else:
            behind, _ = _follow(chain, constraint, start, -1.0)
            joints = np.array(behind[::-1] + ahead[1:])
        traced = np.vstack([traced, wrap(joints)])
        kin = Kinematics(chain, joints)
        small = sigma_min_J(kin.J) < KINEMATIC * chain.reach
        either = _either_side(chain, constraint, joints)
        found.append(
            CriticalCurve(
                joints=joints,
                tips=kin.tip,
                sheets=tuple(sheet_label(constraint, theta) for theta in joints),
                kinds=tuple("kinematic" if s else "algorithmic" for s in small),
                closed=closed,
                either_side=either,
            )
        )
    return found


@dataclass(frozen=True)
class PathMeeting:
    """Where the tip path meets a traced critical curve: time on the path, tip, the curve's kind."""

    time: float
    tip: tuple[float, float]
    kind: str
    sheet: str = ""  # the curve's sheet label where the path meets it
    #: the configuration on the curve there (the branch that meets it); () where the tip stands still
    #: along the curve (every configuration of the curve is over that one point)
    joints: tuple[float, ...] = ()
    curve: int = -1  # index of the curve in the list given to path_meetings


def path_meetings(curves: list[CriticalCurve], t: FloatArray, tips: FloatArray, tolerance: float) -> list[PathMeeting]:
    """Every meeting of the sampled path (t (m,), tips (m, 2)) with the curves' workspace polylines:
    proper crossings of a path chord and a curve segment, and passes within `tolerance` of a curve
    over a single workspace point (the tip stands still along it, such as the base for theta2 =
    theta3: sheets cross there without the count changing)."""
    out = []
    a, b = tips[:-1], tips[1:]
    d = b - a
    for index, curve in enumerate(curves):
        q0 = curve.tips if curve.closed else curve.tips[:-1]
        q1 = np.roll(curve.tips, -1, axis=0) if curve.closed else curve.tips[1:]
        e = q1 - q0
        if float(np.max(np.linalg.norm(curve.tips - curve.tips[0], axis=-1))) <= tolerance:  # a point
            point = curve.tips[0]
            s = np.clip(np.sum((point - a) * d, axis=-1) / np.maximum(np.sum(d * d, axis=-1), 1e-300), 0.0, 1.0)
            gap = np.linalg.norm(a + s[:, None] * d - point, axis=-1)
            for k in np.flatnonzero(gap <= tolerance)[:1]:
                time = float(t[k] + s[k] * (t[k + 1] - t[k]))
                where = (float(point[0]), float(point[1]))
                out.append(PathMeeting(time, where, curve.kind, curve.sheets[0], (), index))
            continue
        # chord a + s d against segment q0 + r e: solve s d - r e = q0 - a for every pair
        cross = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
        w = q0[None, :, :] - a[:, None, :]
        ok = np.abs(cross) > 1e-300
        safe = np.where(ok, cross, 1.0)
        s = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / safe
        r = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / safe
        hit = ok & (s >= 0) & (s < 1) & (r >= 0) & (r < 1)
        for k, j in zip(*np.nonzero(hit), strict=True):
            tip = a[k] + s[k, j] * d[k]
            kind, sheet, joints = curve.kinds[int(j)], curve.sheets[int(j)], tuple(map(float, curve.joints[int(j)]))
            time = float(t[k] + s[k, j] * (t[k + 1] - t[k]))
            out.append(PathMeeting(time, (float(tip[0]), float(tip[1])), kind, sheet, joints, index))
    unique: list[PathMeeting] = []
    for meeting in sorted(out, key=lambda m: m.time):  # two curves over one point meet the path once there
        last = unique[-1] if unique else None
        if (
            last is None
            or abs(meeting.time - last.time) > 1e-9
            or max(map(abs, np.subtract(meeting.tip, last.tip))) > tolerance
            or meeting.sheet != last.sheet
        ):
            unique.append(meeting)
    return unique
