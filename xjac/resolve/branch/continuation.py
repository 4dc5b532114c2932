"""Pseudo-arclength continuation of one segment's solution branch, and singularity localization.

On a segment with geometry c(u), u in [0, 1], the joint trajectory is the curve

    H(theta, u) = [f(theta) - c(u); G(theta)] = 0,    DH = [J_e | -(c'(u); 0)]   (n x n+1)

followed by arclength, so it passes folds (where u turns back) and crossings of det J_e = 0
without dividing by J_e. By Cramer's rule the u-component of the unit tangent is proportional to
det J_e, so a fold is where both change sign; where det J_e changes sign but u keeps increasing,
the branch crosses an algorithmic singularity with finite joint speed (the paper's closed chain).
Each hit is localized by Brent's method (roots.py, scipy's brentq ported) on arclength.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import ChainModel, joint_label
from xjac.numerics.backend import Backend
from xjac.numerics.numpy_backend import NumpyBackend
from xjac.paths import Geometry
from xjac.redundancy.constraints import Constraint, extended_jacobian
from xjac.redundancy.scale import barrier_box, cached_row_scale
from xjac.roots import brent_minimize, brent_root

MAX_STEP = 0.25  # arclength in (theta [rad], u) space
#: near a singular J_e two branches can pass as close as sigma_min(J_e) (an imperfect crossing); steps
#: no longer than NEAR_STEP sigma_min(J_e) (down to NEAR_FLOOR, and not inside a stretch below the
#: singularity threshold, where folds and crossings are stepped over and located) keep the trace on its
#: own branch (the atlas prediction's property test found a trace that
#: jumped 0.04 rad onto the other branch where sigma_min(J_e) was 0.006, and reported a crossing)
NEAR_STEP = 2.0
NEAR_FLOOR = 1e-3
#: ... and only where J itself is well conditioned (sigma_min(J), row-scaled, at least this): at a
#: kinematic fold D H loses rank, and short steps there stall where long ones step over and locate it
NEAR_ALGORITHMIC = 0.1
#: ... or where the branch still advances in u (the tangent's u part above this), which no kinematic
#: fold does: near a kinematic near-singularity two branches also pass close (the Figure 1 arm's
#: class III example stepped 0.25 from one onto the other where sigma_min(J) was 0.01 and
#: sigma_min(J_e) 0.02, and planned the other branch with exit 0: tests/task/test_figure1.py)
NEAR_TURNING = 0.02
MIN_STEP = 1e-9
CORRECTOR_TOLERANCE = 1e-12  # on the row-scaled residual (scale.py): units-free, above round-off
#: a Newton step this small changes nothing: with the residual below ROUND_OFF_FLOOR the corrector
#: has converged as far as round-off allows (the floor of minimize_over_u's Newton too)
STAGNATED = 1e-13
ROUND_OFF_FLOOR = 1e-9
ARC_TOLERANCE = 1e-14
MAX_NODES = 20_000  # continuation steps per segment: a branch that needs more is reported lost
#: a sign change of det J_e whose located point has sigma_min(J_e) (row-scaled) above this is not a
#: crossing but a step onto another branch, retried shorter down to JUMP_FLOOR (below, it is reported)
UNLOCATED = 1e-7
JUMP_FLOOR = 1e-7
#: a turn back in u where J is regular is no kinematic fold but a step onto a nearby branch: the
#: trace backs up to its last node where J is well conditioned and goes on by steps no longer than this
CONFIRM_STEP = 1e-2
MAX_HITS = 100  # singular points on one segment: beyond, det J_e is changing sign by round-off (lost)


@dataclass(frozen=True, eq=False)
class Node:
    """A converged point of the branch with its tangent (unit, in (theta, u) space)."""

    theta: FloatArray
    u: float
    tangent: FloatArray
    det_Je: float
    sigma_min_J: float
    sigma_min_Je: float

    @property
    def z(self) -> FloatArray:
        return np.append(self.theta, self.u)


@dataclass(frozen=True, eq=False)
class Hit:
    """A located singular point of the branch."""

    node: Node
    fold: bool  # the branch turns back in u here: it cannot be followed further in time
    exact: bool  # det J_e changes sign here (else: sigma_min(J_e) below the threshold)


@dataclass(eq=False)
class Trace:
    """What continuation found on one segment: nodes in order of increasing u, and hits."""

    nodes: list[Node] = field(default_factory=list)
    hits: list[Hit] = field(default_factory=list)
    ended: str = "complete"  # complete | fold | stopped | lost
    lost: str = ""  # why the branch could not be followed, when ended == "lost"


@dataclass(frozen=True, eq=False)
class Branch:
    """The system H = 0 of one segment, its rows divided by `scale` (scale.py: units-free)."""

    chain: ChainModel
    constraint: Constraint
    geometry: Geometry
    backend: Backend | None = None  # the plan's backend for this constraint (numerics/); None: numpy
    scale: FloatArray = field(init=False, repr=False)
    #: the open box a barrier criterion confines the branch to (scale.barrier_box), None without one
    box: tuple[FloatArray, FloatArray] | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "scale", cached_row_scale(self.chain, self.constraint))
        low, high = barrier_box(self.constraint, self.chain.n)
        confined = bool(np.any(np.isfinite(low)) or np.any(np.isfinite(high)))
        object.__setattr__(self, "box", (low, high) if confined else None)
        if self.backend is None:
            object.__setattr__(self, "backend", NumpyBackend(self.chain, self.constraint, self.scale))

    @property
    def numerics(self) -> Backend:
        """The backend (set in __post_init__)."""
        assert self.backend is not None
        return self.backend

    def inside(self, theta: FloatArray) -> bool:
        """Whether theta lies in the branch's open box (always, without a barrier): a barrier's G
        has a pole on the walls, so its branch never leaves the box, and a step that lands beyond
        one crossed the pole (a fold next to a limit was stepped over into `lost`, issue 35)."""
        if self.box is None:
            return True
        low, high = self.box
        return bool(np.all((theta > low) & (theta < high)))

    def wall(self, theta: FloatArray) -> str:
        """Why a branch that cannot go on stops at a barrier's wall ('' when it is not near one):
        the path asks for a joint beyond its limit there."""
        if self.box is None:
            return ""
        low, high = self.box
        gap = np.minimum(theta - low, high - theta)
        k = int(np.argmin(gap))
        if not gap[k] < WALL * max(float(high[k] - low[k]), 1.0):
            return ""
        side = low[k] if theta[k] - low[k] < high[k] - theta[k] else high[k]
        return f"it runs into {joint_label(self.chain, k + 1)}'s limit {side:.6g} ({gap[k]:.2g} from it), the pole of the limit margin: the path needs the joint beyond it"

    def residual(self, kin: Kinematics, u: FloatArray) -> FloatArray:
        """[f - c(u); G] / scale, shape (..., n)."""
        H = np.concatenate(
            [self.chain.task_difference(kin.tip, self.geometry.point(u)), self.constraint.value(kin)], axis=-1
        )
        return H / self.scale

    def jacobian(self, kin: Kinematics) -> FloatArray:
        """J_e with its rows divided by `scale`, shape (..., n, n)."""
        return extended_jacobian(self.constraint, kin) / self.scale[:, None]

    def evaluate(self, z: FloatArray) -> tuple[FloatArray, FloatArray]:
        """H(z) (n,) and DH(z) (n, n + 1) from one shared Kinematics (rows scaled)."""
        u = np.array(z[-1])
        column = np.zeros((self.chain.n, 1))
        m = self.chain.m
        column[:m, 0] = -self.geometry.tangent(u) / self.scale[:m]
        F, J_e = self.numerics.system(z[:-1], self.geometry.point(u))
        return F, np.hstack([J_e, column])

    def node(self, z: FloatArray, previous_tangent: FloatArray, D: FloatArray | None = None) -> Node:
        """A Node at converged z; its tangent is oriented along `previous_tangent`."""
        if D is None:
            D = self.evaluate(z)[1]
        tangent, det, s_j, s_e = self.numerics.node_measures(D, previous_tangent)
        return Node(z[:-1].copy(), float(z[-1]), tangent, det, s_j, s_e)

    def correct(
        self, z_guess: FloatArray, anchor: FloatArray, direction: FloatArray, arc: float
    ) -> tuple[FloatArray, FloatArray] | None:
        """Newton on [H(z); direction . (z - anchor) - arc] = 0 from z_guess.

        Returns the converged z with DH there, or None when Newton diverges or stalls.
        """
        z = z_guess.copy()
        for _ in range(12):
            H, D = self.evaluate(z)
            F = np.append(H, direction @ (z - anchor) - arc)
            if np.max(np.abs(F)) < CORRECTOR_TOLERANCE:
                return z, D
            system = np.vstack([D, direction])
            step = self.numerics.solve(system, -F)
            if not np.all(np.isfinite(step)) or np.max(np.abs(step)) > 0.5:
                return None
            if np.max(np.abs(step)) < STAGNATED and np.max(np.abs(F)) < ROUND_OFF_FLOOR:
                # converged as far as round-off lets it: next to a singular J, G's round-off floor
                # is about eps / sigma_min(J) (1e-11 at sigma_min(J) = 3e-5), above the tolerance;
                # without this the trace was 'lost' on the way into a kinematic fold (issue 35)
                return z, D
            z = z + step
        return None


def start_node(branch: Branch, theta: FloatArray, u: float) -> Node:
    """The node at a converged start, its tangent pointing towards increasing u."""
    z = np.append(theta, u)
    D = branch.evaluate(z)[1]
    # The tangent spans the null space of D: the last right singular vector.
    tangent = np.linalg.svd(D)[2][-1]
    if tangent[-1] < 0:
        tangent = -tangent
    return branch.node(z, tangent, D)


def _det(node: Node) -> float:
    return node.det_Je


def _turn(node: Node) -> float:
    return float(node.tangent[-1])


class _Unreachable(Exception):
    """The corrector could not reach a trial point on the chord's hyperplane."""


def _on_chord(
    branch: Branch, left: Node, right: Node, key: Callable[[Node], float]
) -> tuple[Callable[[float], float], dict[float, Node], float]:
    """key along the branch as a function of arclength s on the chord from `left`, the nodes it met, and
    the chord's length."""
    direction = left.tangent
    span = float(direction @ (right.z - left.z))
    met: dict[float, Node] = {0.0: left, span: right}

    def along(s: float) -> float:
        node = met.get(s)
        if node is None:
            found = branch.correct(left.z + s * direction, left.z, direction, s)
            if found is None:
                raise _Unreachable
            node = met[s] = branch.node(found[0], direction, found[1])
        return key(node)

    return along, met, span


def _root_on_chord(branch: Branch, left: Node, right: Node, key: Callable[[Node], float] = _det) -> tuple[Node, bool]:
    """key = 0 (det J_e, or the tangent's u-component) between two nodes by Brent's method on
    arclength (roots.brent_root, to ARC_TOLERANCE); (node, converged)."""
    along, met, span = _on_chord(branch, left, right, key)
    if key(right) == 0.0:
        return right, True
    try:
        s = brent_root(along, 0.0, span, xtol=ARC_TOLERANCE, maxiter=100)
        along(s)
    except _Unreachable:
        return list(met.values())[-1], False  # the last point reached (the right node if none)
    except ValueError:  # no sign change after all (round-off at the ends): the right node stands
        return right, True
    return met[s], True


def _subdivide(branch: Branch, left: Node, right: Node, parts: int = 8) -> list[Node]:
    """Nodes from left to right in `parts` small continuation steps (None entries dropped)."""
    total = float(left.tangent @ (right.z - left.z))
    nodes, node = [left], left
    for _ in range(1, parts):
        h = total / parts
        found = branch.correct(node.z + h * node.tangent, node.z, node.tangent, h)
        if found is None:
            break
        node = branch.node(found[0], node.tangent, found[1])
        nodes.append(node)
    return nodes + [right]


def localize(branch: Branch, left: Node, right: Node, depth: int = 0, key: Callable[[Node], float] = _det) -> Node:
    """The point between two nodes where key = 0: det J_e (a crossing or fold), or the tangent's
    u-component (where the branch turns back). Brent's method; where the corrector cannot reach a trial
    point on the chord's hyperplane, the step is subdivided along the branch and retried."""
    found, converged = _root_on_chord(branch, left, right, key)
    if converged or depth >= 4:
        return found
    nodes = _subdivide(branch, left, right)
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        if key(a) != 0.0 and np.sign(key(a)) != np.sign(key(b)):
            return localize(branch, a, b, depth + 1, key)
    return found


def minimize_along(branch: Branch, left: Node, right: Node, key: str = "sigma_min_Je", depth: int = 0) -> Node:
    """The point between two nodes where the node's `key` (sigma_min_Je or sigma_min_J) is least:
    the step is subdivided along the branch (three times, each keeping the two sub-steps around the
    least value), then bounded Brent minimization (roots.brent_minimize) on arclength in the last bracket. Subdividing first keeps
    the search on the branch where a long chord's hyperplanes would miss a sharp (V-shaped) minimum."""
    if depth < 3:
        nodes = _subdivide(branch, left, right)
        k = int(np.argmin([getattr(node, key) for node in nodes]))
        a, b = nodes[max(k - 1, 0)], nodes[min(k + 1, len(nodes) - 1)]
        if a is not b:
            return minimize_along(branch, a, b, key, depth + 1)

    def value(node: Node) -> float:
        return float(getattr(node, key))

    along, met, span = _on_chord(branch, left, right, value)

    try:  # a trial point the corrector cannot reach ends the search (the best point so far stands)
        brent_minimize(along, min(0.0, span), max(0.0, span), xatol=1e-12)
    except _Unreachable:
        pass
    return min(met.values(), key=value)


def minimize_over_u(branch: Branch, left: Node, right: Node, key: str) -> Node | None:
    """The point between two nodes where the node's `key` is least, with the branch taken as a
    graph over u (each trial point Newton's at that u, from the chord between the nodes): where the branch
    advances in u at both ends. Arclength chords miss a V-shaped minimum where the branch turns
    fast in the joints (a kinematic touch: the hyperplanes no longer cut it); u does not turn.
    None where the branch turns back in u, or no trial point could be reached."""
    if left.tangent[-1] <= 0.0 or right.tangent[-1] <= 0.0 or not right.u > left.u:
        return None
    met: list[Node] = []

    e_u = np.zeros(left.z.size)
    e_u[-1] = 1.0

    def value(u: float) -> float:
        w = (u - left.u) / (right.u - left.u)
        guess = (1.0 - w) * left.z + w * right.z  # Newton at this u, from the chord between the nodes
        z = guess
        for _ in range(30):  # next to a singular J, G's round-off floor is eps / sigma_min(J): about
            H, D = branch.evaluate(z)  # 1e-11 at a touch of 1e-5, above CORRECTOR_TOLERANCE, so
            step = branch.numerics.solve(np.vstack([D, e_u]), -np.append(H, 0.0))  # steps decide
            if not np.all(np.isfinite(step)) or float(np.max(np.abs(step))) > 0.5:
                return math.inf
            z = z + step
            if float(np.max(np.abs(step))) < 1e-12 and float(np.max(np.abs(H))) < 1e-9:
                break
        else:
            return math.inf
        if float(np.max(np.abs(z - guess))) > DRIFT * float(np.linalg.norm(right.z - left.z)):
            return math.inf  # reached on another branch
        node = branch.node(z, left.tangent, branch.evaluate(z)[1])
        met.append(node)
        return float(getattr(node, key))

    brent_minimize(value, left.u, right.u, xatol=1e-13)
    return min(met, key=lambda node: float(getattr(node, key))) if met else None


def _least(branch: Branch, left: Node, right: Node, key: str) -> Node:
    """The least `key` between two nodes, by arclength chords and by u, whichever found less."""
    best = minimize_along(branch, left, right, key)
    by_u = minimize_over_u(branch, left, right, key)
    return by_u if by_u is not None and getattr(by_u, key) < getattr(best, key) else best


def minimize_sigma(branch: Branch, left: Node, right: Node) -> Node:
    """The point between two nodes where sigma_min(J_e) is least."""
    return _least(branch, left, right, "sigma_min_Je")


def _touch(branch: Branch, nodes: list[Node], new: Node, threshold: float) -> Hit | None:
    """A singular point the branch touches without det J_e changing sign: where sigma_min(J) or
    sigma_min(J_e) has a local minimum at the middle of the last three nodes, refined between the
    outer two, below the threshold there (a kinematic singularity on an `optimal` constraint only
    touches det J_e = 0: the null vector's normalization keeps its sign)."""
    if len(nodes) < 2:
        return None
    a, b = nodes[-2], nodes[-1]
    for key in ("sigma_min_J", "sigma_min_Je"):
        middle = getattr(b, key)
        if middle <= getattr(a, key) and middle <= getattr(new, key) and middle < 50 * threshold:
            located = _least(branch, a, new, key)
            if located.sigma_min_Je < threshold or located.sigma_min_J < threshold:
                return Hit(located, fold=False, exact=False)
    return None


def _final_step(branch: Branch, node: Node) -> tuple[FloatArray, FloatArray] | None:
    """Land exactly on u = 1 from a node whose predictor would overshoot it."""
    e_u = np.zeros(node.z.size)
    e_u[-1] = 1.0
    reach = (1.0 - node.u) / node.tangent[-1]
    return branch.correct(node.z + reach * node.tangent, node.z, e_u, 1.0 - node.u)


def march(branch: Branch, node: Node, u_target: float, step: float = 0.02) -> FloatArray | None:
    """theta on the branch at u_target, reached from `node` (u <= u_target) by short continuation
    steps, so it cannot jump to another preimage; None where the branch cannot be followed there."""
    current = node
    for _ in range(4000):
        remaining = u_target - current.u
        if remaining <= 1e-15:
            return current.theta
        if current.tangent[-1] <= 0.0:
            return None
        reach = remaining / current.tangent[-1]
        if reach <= step:
            e_u = np.zeros(current.z.size)
            e_u[-1] = 1.0
            found = branch.correct(current.z + reach * current.tangent, current.z, e_u, remaining)
            return None if found is None or not branch.inside(found[0][:-1]) else found[0][:-1]
        found = branch.correct(current.z + step * current.tangent, current.z, current.tangent, step)
        if found is None or not branch.inside(found[0][:-1]):
            return None
        current = branch.node(found[0], current.tangent, found[1])
    return None


#: sigma_min(J) (units-free) at a crossing step's ends below which a kinematic root is looked for
KINEMATIC_NEAR = 0.05

#: a lost branch this close to a barrier's wall (a fraction of the joint's range) ran into it
WALL = 1e-3

#: a corrected node farther than this many step lengths from its prediction may be on another branch
DRIFT = 0.5


def _reject(node: Node, new: Node, h: float | None) -> bool:
    """A step to retry shorter: the tangent turned by more than 26 degrees, or the corrector moved
    the node more than DRIFT h from its prediction (Allgower and Georg's distance test). Without the
    second, a step over a stretch where the branch turns fast (a line passing 6 mm from the base of
    the closed chain, where theta1 turns by pi) landed on the other branch nearby, and the sign
    change of det J_e across the jump was reported as a crossing (found by the atlas prediction's
    property test)."""
    if new.tangent @ node.tangent < 0.9:
        return True
    return h is not None and float(np.linalg.norm(new.z - (node.z + h * node.tangent))) > DRIFT * h


def _lost(result: Trace, node: Node, threshold: float, why: str) -> Trace:
    """End a trace that cannot go on. Near a singular J_e that is a hit (near); elsewhere it is not
    a singularity at all, and is reported as what it is: the branch was lost."""
    if node.sigma_min_Je < threshold:
        result.hits.append(Hit(node, fold=False, exact=False))
    result.ended, result.lost = "lost", why
    return result


@dataclass(eq=False)
class _Walk:
    """A trace between its steps: what it found so far, the step size, and the stretch state
    (a stretch: sigma_min(J_e) below the threshold, reported once)."""

    branch: Branch
    result: Trace
    threshold: float
    stop_at_hits: bool
    node: Node
    h: float
    in_stretch: bool
    reported: bool
    confirm: float | None = None  # set once a turn where J is regular sent the trace back


#: what a hit arm decides for a step from `node` to `new` (None: the arm does not apply)
TAKE, RETRY, BACK, END = "take", "retry", "back", "end"


def _crossing(walk: _Walk, node: Node, new: Node, landing: bool) -> str | None:
    """det J_e changes sign across the step: a crossing (or a fold, where the branch turns in u)."""
    if not (node.det_Je != 0.0 and np.sign(new.det_Je) != np.sign(node.det_Je)):
        return None
    branch, result, threshold = walk.branch, walk.result, walk.threshold
    located = localize(branch, node, new)
    if located.sigma_min_J >= threshold and min(node.sigma_min_J, new.sigma_min_J) < KINEMATIC_NEAR:
        # J itself nearly singular in the step: det J_e may change sign twice within 1e-6 s
        # about a kinematic singularity and the root found be the other one, typed
        # algorithmic (the audit's four-link case); the step's least sigma_min(J) is the hit
        least = _least(branch, node, new, "sigma_min_J")
        if least.sigma_min_J < threshold:
            located = least
    if located.sigma_min_Je > UNLOCATED and walk.h > JUMP_FLOOR:
        # det J_e changes sign across the step but no point between has a singular J_e: the
        # step crossed onto a nearby branch (a path grazing the base of the closed chain has
        # branches 1e-5 apart, and 1,579 such 'crossings' were reported): retry shorter
        walk.h = 0.5 * min(walk.h, (1.0 - node.u) / node.tangent[-1] if landing else walk.h)
        return RETRY
    fold = bool(new.tangent[-1] < 0.0)
    if result.hits and abs(result.hits[-1].node.u - located.u) < 1e-6:
        result.hits[-1] = Hit(located, fold=fold, exact=True)  # the touch just reported is this crossing
    else:
        result.hits.append(Hit(located, fold=fold, exact=True))
    walk.reported = True
    if fold or walk.stop_at_hits:
        result.nodes.append(located)
        result.ended = "fold" if fold else "stopped"
        return END
    return TAKE


def _turning_back(walk: _Walk, node: Node, new: Node, landing: bool) -> str | None:
    """The branch turns back in u with det J_e keeping its sign: a fold at a kinematic
    singularity, where D H itself loses rank and the tangent's orientation flips with it."""
    if not (node.tangent[-1] > 0.0 and new.tangent[-1] <= 0.0):
        return None
    result = walk.result
    located = localize(walk.branch, node, new, key=_turn)
    back = _back_up(result, located, walk.threshold, walk.confirm)
    if back is not None:
        # J regular there: no kinematic fold, the trace is on a nearby branch. Near a
        # kinematic singularity branches pass close (branch_jump_six_links: a 0.1 step
        # landed beside the branch that reaches J singular at 0.901813 s, and this turn,
        # the other branch's, was reported as an algorithmic fold at 0.900882 s)
        walk.node, walk.h, walk.confirm = back, CONFIRM_STEP, located.u
        return BACK
    result.hits.append(Hit(located, fold=True, exact=False))
    result.nodes.append(located)
    result.ended = "fold"
    return END


def _stopped_at(walk: _Walk, located: Node) -> str:
    """With stop_at_hits, the trace ends at `located` (later nodes dropped); else it goes on."""
    if not walk.stop_at_hits:
        return TAKE
    walk.result.nodes = [n for n in walk.result.nodes if n.u < located.u] + [located]
    walk.result.ended = "stopped"
    return END


def _touching(walk: _Walk, node: Node, new: Node, landing: bool) -> str | None:
    """sigma_min(J_e) dips below the threshold between nodes without det J_e changing sign."""
    if walk.in_stretch:
        return None
    result = walk.result
    touched = _touch(walk.branch, result.nodes, new, walk.threshold)
    if touched is None or (result.hits and abs(result.hits[-1].node.u - touched.node.u) < 1e-6):
        return None  # none, or already reported
    result.hits.append(touched)
    walk.in_stretch = walk.reported = True
    return _stopped_at(walk, touched.node)


def _stretch_ends(walk: _Walk, node: Node, new: Node, landing: bool) -> str | None:
    """A stretch below the threshold is over (or the segment is): reported once, at its least
    sigma_min(J_e)."""
    if not (walk.in_stretch and not walk.reported and (new.sigma_min_Je > node.sigma_min_Je or new.u >= 1.0)):
        return None
    if new.sigma_min_Je > node.sigma_min_Je:
        left = walk.result.nodes[-2] if len(walk.result.nodes) > 1 else node
        located = minimize_sigma(walk.branch, left, new)
    else:
        located = new
    walk.result.hits.append(Hit(located, fold=False, exact=False))
    walk.reported = True
    return _stopped_at(walk, located)


#: the singular points a step can find, asked in this order; the first that applies decides
HIT_ARMS: tuple[Callable[[_Walk, Node, Node, bool], str | None], ...] = (
    _crossing,
    _turning_back,
    _touching,
    _stretch_ends,
)


def trace(branch: Branch, start: Node, threshold: float, stop_at_hits: bool) -> Trace:
    """Follow the branch from `start` to u = 1, locating every singular point on the way.

    Stops at a fold (the branch cannot go on in u), at any hit when `stop_at_hits`, or when the
    step size falls below MIN_STEP, the steps exceed MAX_NODES or the hits MAX_HITS ('lost',
    reported as a hit at the last node). Each accepted step is put to the hit arms (HIT_ARMS: a
    crossing, a turn back in u, a touch, the end of a stretch where sigma_min(J_e) stays below
    `threshold` without det J_e changing sign, reported once at its least sigma_min(J_e)).
    """
    low = start.sigma_min_Je < threshold
    walk = _Walk(branch, Trace(nodes=[start]), threshold, stop_at_hits, start, 0.2 * MAX_STEP, low, low)
    result = walk.result
    steps = 0
    while walk.node.u < 1.0:
        node = walk.node
        steps += 1
        if steps > MAX_NODES:
            return _lost(result, node, threshold, f"more than {MAX_NODES} continuation steps on one segment")
        if len(result.hits) > MAX_HITS:  # a path grazing the base gave 1,579, none of them singular, in 3 min
            return _lost(result, node, threshold, f"more than {MAX_HITS} singular points on one segment")
        landing = node.tangent[-1] > 0 and node.u + walk.h * node.tangent[-1] >= 1.0
        found = _final_step(branch, node) if landing else None
        predicted = None  # the final step lands on u = 1 from its own prediction: no drift test
        if found is None:
            if landing:
                walk.h = 0.5 * (1.0 - node.u) / node.tangent[-1]
            found = branch.correct(node.z + walk.h * node.tangent, node.z, node.tangent, walk.h)
            predicted = walk.h
        new = None if found is None else branch.node(found[0], node.tangent, found[1])
        if new is None or _reject(node, new, predicted) or not branch.inside(new.theta):
            walk.h *= 0.5
            if walk.h < MIN_STEP:
                return _lost(
                    result,
                    node,
                    threshold,
                    branch.wall(node.theta) or "the corrector failed at every step size down to 1e-9",
                )
            continue
        below = new.sigma_min_Je < threshold
        if below and not walk.in_stretch:
            walk.in_stretch, walk.reported = True, False
        action = next((a for a in (arm(walk, node, new, landing) for arm in HIT_ARMS) if a is not None), TAKE)
        if action == END:
            return result
        if action in (RETRY, BACK):
            continue
        if not below:
            walk.in_stretch = False
        result.nodes.append(new)
        walk.node = new
        walk.h = min(1.5 * walk.h, MAX_STEP)
        if not below and (new.sigma_min_J >= NEAR_ALGORITHMIC or new.tangent[-1] > NEAR_TURNING):
            walk.h = min(walk.h, max(NEAR_STEP * new.sigma_min_Je, NEAR_FLOOR))
        if walk.confirm is not None:
            walk.h = min(walk.h, CONFIRM_STEP)  # past where the trace had turned, and on by short steps
    return result


def _back_up(result: Trace, located: Node, threshold: float, confirm: float | None) -> Node | None:
    """Where to go on from when a turn back in u is located where J is regular (no kinematic fold):
    the last node with J well conditioned (the nodes after it dropped), once per trace; None to
    report the turn as a fold (J singular there, or already confirmed by short steps)."""
    if located.sigma_min_J < threshold or confirm is not None:
        return None
    keep = max((k for k, n in enumerate(result.nodes) if n.sigma_min_J >= NEAR_ALGORITHMIC), default=0)
    if result.hits and result.hits[-1].node.u > result.nodes[keep].u:
        return None
    del result.nodes[keep + 1 :]
    return result.nodes[-1]
