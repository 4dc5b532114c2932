"""The compiled per-sample numerics of a spatial chain (a URDF arm) with any number n - m >= 1 of
redundant freedoms: Newton on [f - x; G] = 0, J_e and the diagnostics, one sample at a time in
numba loops.

The formulas are numpy_backend's for kinematics/spatial.py's chain, written out per sample:

- product of exponentials: q_k, w_k (world joint origins and axes), the tip position p and frame R;
- J: w_k x (p - q_k) (revolute) or w_k (prismatic), and the angular rows w_k (revolute) for a pose;
- the task difference: p - x, and for a pose log(R R_x^T) (the SO(3) log by Shepperd's quaternion);
- the null basis N (n, n - m): the last columns of Q in J^T = Q R by Householder reflections as
  LAPACK makes them, the last one's sign making det [J^T N] > 0, as null_basis gives it, so both
  backends have the same N (with n = m + 1 the direction of the cofactors of a last row);
- Optimal: G = N^T grad g and dG/dtheta = N^T (Hess g - sum_b q_b Hess f_b) with
  q = (J J^T + ridge)^-1 J grad g (constraints.Optimal), the task's second derivatives from the Lie
  brackets (spatial.hessian_of);
- joint_equality and joint_held (one spare freedom): G = theta_i - theta_j, theta_i - value.

- manipulability det(M), M = J_p J_p^T of the position rows: dM and d2M from the position rows'
  first and second derivatives by the Lie brackets (spatial.hessian_of, spatial.third_of, the
  latter made per pair (l, q) and not stored), det differentiated row by row (criteria.Manipulability:
  det is multilinear in the rows, exact at singular M too).

- obstacle clearance (criteria.ObstacleClearance, revolute chains): each Gauss node x of a
  listed link moves by dx_l = w_l x (x - q_l), d2x_lm = w_l x dx_m (l <= m), with the core's rho;
- a tool axis (m = 5): the rows b_i . d of d = R a and their derivatives b_i . (w_k x d),
  b_i . (w_a x (w_b x d)).

`encode` says which constraints it knows (criteria: joint centering, joint-limit margin,
manipulability, obstacle clearance and their sums); every other one takes the numpy backend.

The chunked drivers (correct, diagnose, check and their ranges) restate kernel.py's: numba's disk
cache keys a function by its source position and argument types, so one driver bound to both
kernels' `_system` was served the other kernel's code from the cache (tried: wrong answers), and a
driver taking `_system` as an argument missed the cache in every process (tried: each run
recompiled). Both copies are held to the numpy backend by the same tests. `load()` compiles the functions once (cached on
disk) after kernel.load(), whose LU solve and Hermite prediction it shares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.spatial import SpatialChain
from xjac.numerics import kernel
from xjac.redundancy.constraints import JointEquality, JointHeld, Optimal
from xjac.redundancy.criteria import (
    CORES,
    JointCentering,
    JointLimitMargin,
    Manipulability,
    ObstacleClearance,
    WeightedSum,
)

KIND_OPTIMAL, KIND_JOINT_EQUALITY, KIND_JOINT_HELD = 0, 1, 2
TERM_CENTERING, TERM_LIMITS, TERM_MANIPULABILITY, TERM_CLEARANCE = 1, 2, 3, 4
#: a clearance term's row of `solids`: core (CORES' index), the core's a and b, the node count S,
#: then S Gauss nodes and S weights on [0, 1]
SOLID_HEAD = 8
TINY = 1e-300
CHUNK = kernel.CHUNK
SHIFT = kernel.SHIFT
prange = range  # numba.prange once compiled (load)


@dataclass(frozen=True, eq=False)
class SpatialEncoded:
    """A spatial chain and constraint as the compiled loops read them."""

    origins: FloatArray  # (n, 4, 4)
    axes: FloatArray  # (n, 3)
    revolute: FloatArray  # (n,) 1.0 for a revolute joint, 0.0 for a prismatic one
    tip: FloatArray  # (4, 4)
    pose: int  # 1: the task is the tip's pose (m = 6), 2: a tool axis (m = 5), 0: its position (m = 3)
    kind: int
    codes: np.ndarray  # (T,) int64 TERM_* of each weighted criterion term
    weights: FloatArray  # (T,)
    vectors: FloatArray  # (T, 2, n): center/width or low/high; a clearance's link mask in [t, 0]
    ints: np.ndarray  # (2,) int64: the joints of joint_equality, or the held joint
    value: float  # the held joint's value
    solids: FloatArray  # (T, SOLID_HEAD + 2 S): each clearance term's core and nodes (zeros elsewhere)
    direction: FloatArray  # (4, 3): a tool-axis task's axis a (tip frame) and chart rows b1, b2, b3


Term = tuple[int, float, FloatArray, FloatArray]


def _solid_row(c: ObstacleClearance) -> FloatArray:
    s, w = np.polynomial.legendre.leggauss(c.nodes)  # criteria.gauss_nodes, not frozen
    return np.concatenate([[CORES.index(c.core)], c.a, c.b, [c.nodes], 0.5 * (s + 1.0), 0.5 * w])


def _terms(criterion: object, weight: float, chain: SpatialChain, out: list[Term]) -> bool:
    n = chain.n
    vectors, solid = np.zeros((2, n)), np.zeros(SOLID_HEAD)
    if isinstance(criterion, WeightedSum):
        return all(_terms(part, weight * w, chain, out) for w, part in criterion.terms)
    if isinstance(criterion, ObstacleClearance):
        if any(chain.prismatic) or max(criterion.links) > n:  # the criterion refuses these itself
            return False
        vectors[0, np.array(criterion.links) - 1] = 1.0
        out.append((TERM_CLEARANCE, weight, vectors, _solid_row(criterion)))
        return True
    if isinstance(criterion, JointCentering):
        vectors[0], vectors[1] = np.broadcast_to(criterion.center, n), np.broadcast_to(criterion.width, n)
        out.append((TERM_CENTERING, weight, vectors, solid))
    elif isinstance(criterion, JointLimitMargin):  # a joint without limits (+-inf) has no barrier
        vectors[0], vectors[1] = np.broadcast_to(criterion.low, n), np.broadcast_to(criterion.high, n)
        out.append((TERM_LIMITS, weight, vectors, solid))
    elif isinstance(criterion, Manipulability):
        out.append((TERM_MANIPULABILITY, weight, vectors, solid))
    else:
        return False
    return True


def encode(constraint: object, chain: SpatialChain) -> SpatialEncoded | None:
    """The encoding of a constraint on a spatial chain, or None where the compiled loops do not know
    it: another criterion, or a one-row constraint (joint_equality, a held joint) where the chain
    has more than one redundant freedom (its J_e would not be square)."""
    n = chain.n
    if chain.redundancy < 1:
        return None
    origins, axes = np.ascontiguousarray(chain.origins, dtype=float), np.ascontiguousarray(chain.axes, dtype=float)
    revolute, tip = np.array([0.0 if p else 1.0 for p in chain.prismatic]), np.ascontiguousarray(chain.tip, dtype=float)
    pose = {"position": 0, "pose": 1, "axis": 2}[chain.frame]
    direction = np.zeros((4, 3))
    if chain.frame == "axis" and chain.tool_axis is not None and chain.chart is not None:
        direction[0], direction[1:] = chain.tool_axis, chain.chart
    codes, weights, vectors, solids = np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, 2, n)), np.zeros((0, 8))
    if chain.redundancy != 1 and not isinstance(constraint, Optimal):  # one row: one spare freedom
        return None
    if isinstance(constraint, JointEquality) and max(constraint.joints) <= n:
        ints = np.array([constraint.joints[0] - 1, constraint.joints[1] - 1], dtype=np.int64)
        return SpatialEncoded(
            origins,
            axes,
            revolute,
            tip,
            pose,
            KIND_JOINT_EQUALITY,
            codes,
            weights,
            vectors,
            ints,
            0.0,
            solids,
            direction,
        )
    if isinstance(constraint, JointHeld) and constraint.joint <= n:
        ints = np.array([constraint.joint - 1, 0], dtype=np.int64)
        held = float(constraint.held)
        return SpatialEncoded(
            origins, axes, revolute, tip, pose, KIND_JOINT_HELD, codes, weights, vectors, ints, held, solids, direction
        )
    if isinstance(constraint, Optimal):
        terms: list[Term] = []
        if not _terms(constraint.criterion, 1.0, chain, terms):
            return None
        width = max(len(t[3]) for t in terms)
        solids = np.array([np.pad(t[3], (0, width - len(t[3]))) for t in terms], dtype=float)
        return SpatialEncoded(
            origins,
            axes,
            revolute,
            tip,
            pose,
            KIND_OPTIMAL,
            np.array([t[0] for t in terms], dtype=np.int64),
            np.array([t[1] for t in terms], dtype=float),
            np.array([t[2] for t in terms], dtype=float).reshape(-1, 2, n),
            np.zeros(2, dtype=np.int64),
            0.0,
            solids,
            direction,
        )
    return None


# --- the per-sample functions (numba's subset of Python; compiled by load()) -----------------------


def _rotvec(R, out, at):  # noqa: ANN001, ANN202
    """spatial.rotation_vector of R (3, 3) into out[at:at + 3] (Shepperd's quaternion, w >= 0)."""
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    s0, s1, s2, s3 = 1 + 2 * R[0, 0] - trace, 1 + 2 * R[1, 1] - trace, 1 + 2 * R[2, 2] - trace, 1 + trace
    pick, top = 0, s0
    if s1 > top:
        pick, top = 1, s1
    if s2 > top:
        pick, top = 2, s2
    if s3 > top:
        pick, top = 3, s3
    big = 0.5 * math.sqrt(max(top, 1e-300))
    s = 0.25 / big
    if pick == 0:
        x, y, z, w = big, (R[0, 1] + R[1, 0]) * s, (R[0, 2] + R[2, 0]) * s, (R[2, 1] - R[1, 2]) * s
    elif pick == 1:
        x, y, z, w = (R[0, 1] + R[1, 0]) * s, big, (R[1, 2] + R[2, 1]) * s, (R[0, 2] - R[2, 0]) * s
    elif pick == 2:
        x, y, z, w = (R[0, 2] + R[2, 0]) * s, (R[1, 2] + R[2, 1]) * s, big, (R[1, 0] - R[0, 1]) * s
    else:
        x, y, z, w = (R[2, 1] - R[1, 2]) * s, (R[0, 2] - R[2, 0]) * s, (R[1, 0] - R[0, 1]) * s, big
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    norm = math.sqrt(x * x + y * y + z * z)
    angle = 2.0 * math.atan2(norm, w)
    factor = angle / max(norm, 1e-300) if norm > 1e-8 else 2.0 + norm * norm / 3.0
    out[at], out[at + 1], out[at + 2] = x * factor, y * factor, z * factor


def _rotmat(v0, v1, v2, R):  # noqa: ANN001, ANN202
    """spatial.rotation_matrix (Rodrigues) of the rotation vector (v0, v1, v2) into R (3, 3)."""
    angle = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if angle < 1e-8:
        a, b = 1.0 - angle * angle / 6.0, 0.5 - angle * angle / 24.0
    else:
        a, b = math.sin(angle) / angle, (1.0 - math.cos(angle)) / (angle * angle)
    K = ((0.0, -v2, v1), (v2, 0.0, -v0), (-v1, v0, 0.0))
    for i in range(3):
        for j in range(3):
            kk = K[i][0] * K[0][j] + K[i][1] * K[1][j] + K[i][2] * K[2][j]
            R[i, j] = (1.0 if i == j else 0.0) + a * K[i][j] + b * kk


def _frames(c, theta, q, w, p, Rt, R, T):  # noqa: ANN001, ANN202
    """spatial.frames: q (n, 3), w (n, 3), the tip position p (3) and rotation Rt (3, 3); R and T
    (3, 3) are scratch."""
    origins, axes, revolute, tip = c[0], c[1], c[2], c[3]
    n = theta.size
    t0 = t1 = t2 = 0.0
    for i in range(3):
        for j in range(3):
            R[i, j] = 1.0 if i == j else 0.0
    for k in range(n):
        origin = origins[k]
        t0, t1, t2 = (
            t0 + R[0, 0] * origin[0, 3] + R[0, 1] * origin[1, 3] + R[0, 2] * origin[2, 3],
            t1 + R[1, 0] * origin[0, 3] + R[1, 1] * origin[1, 3] + R[1, 2] * origin[2, 3],
            t2 + R[2, 0] * origin[0, 3] + R[2, 1] * origin[1, 3] + R[2, 2] * origin[2, 3],
        )
        for i in range(3):
            for j in range(3):
                T[i, j] = R[i, 0] * origin[0, j] + R[i, 1] * origin[1, j] + R[i, 2] * origin[2, j]
        x, y, z = axes[k, 0], axes[k, 1], axes[k, 2]
        q[k, 0], q[k, 1], q[k, 2] = t0, t1, t2
        for i in range(3):
            w[k, i] = T[i, 0] * x + T[i, 1] * y + T[i, 2] * z
        if revolute[k] == 0.0:
            t0, t1, t2 = t0 + theta[k] * w[k, 0], t1 + theta[k] * w[k, 1], t2 + theta[k] * w[k, 2]
            for i in range(3):
                for j in range(3):
                    R[i, j] = T[i, j]
            continue
        cs, sn = math.cos(theta[k]), math.sin(theta[k])
        v = 1.0 - cs
        r00, r01, r02 = cs + x * x * v, x * y * v - z * sn, x * z * v + y * sn
        r10, r11, r12 = y * x * v + z * sn, cs + y * y * v, y * z * v - x * sn
        r20, r21, r22 = z * x * v - y * sn, z * y * v + x * sn, cs + z * z * v
        for i in range(3):
            a0, a1, a2 = T[i, 0], T[i, 1], T[i, 2]
            R[i, 0] = a0 * r00 + a1 * r10 + a2 * r20
            R[i, 1] = a0 * r01 + a1 * r11 + a2 * r21
            R[i, 2] = a0 * r02 + a1 * r12 + a2 * r22
    for i in range(3):
        p[i] = (t0, t1, t2)[i] + R[i, 0] * tip[0, 3] + R[i, 1] * tip[1, 3] + R[i, 2] * tip[2, 3]
        for j in range(3):
            Rt[i, j] = R[i, 0] * tip[0, j] + R[i, 1] * tip[1, j] + R[i, 2] * tip[2, j]


def _task_rows(pose):  # noqa: ANN001, ANN202
    """m: 3 for a position task (pose 0), 6 for a pose (1), 5 for a tool axis (2)."""
    return 6 if pose == 1 else (5 if pose == 2 else 3)


def _tool(D, Rt):  # noqa: ANN001, ANN202
    """d = R a, the tool axis in the world, and its chart coordinates b1.d, b2.d (D: a, b1, b2, b3)."""
    d0 = Rt[0, 0] * D[0, 0] + Rt[0, 1] * D[0, 1] + Rt[0, 2] * D[0, 2]
    d1 = Rt[1, 0] * D[0, 0] + Rt[1, 1] * D[0, 1] + Rt[1, 2] * D[0, 2]
    d2 = Rt[2, 0] * D[0, 0] + Rt[2, 1] * D[0, 1] + Rt[2, 2] * D[0, 2]
    return d0, d1, d2, D[1, 0] * d0 + D[1, 1] * d1 + D[1, 2] * d2, D[2, 0] * d0 + D[2, 1] * d1 + D[2, 2] * d2


def _chart_direction(D, x, y):  # noqa: ANN001, ANN202
    """spatial.SpatialChain.direction: x b1 + y b2 + sqrt(1 - x^2 - y^2) b3."""
    z = math.sqrt(max(1.0 - x * x - y * y, 0.0))
    return (
        x * D[1, 0] + y * D[2, 0] + z * D[3, 0],
        x * D[1, 1] + y * D[2, 1] + z * D[3, 1],
        x * D[1, 2] + y * D[2, 2] + z * D[3, 2],
    )


def _axis_angle(D, vx, vy, tx, ty):  # noqa: ANN001, ANN202
    """The angle between the directions of chart values (vx, vy) and (tx, ty), as task_error takes
    it: 2 asin(chord / 2) where they are close (cosine > 0.9), acos of the cosine elsewhere."""
    u0, u1, u2 = _chart_direction(D, vx, vy)
    t0, t1, t2 = _chart_direction(D, tx, ty)
    cosine = min(max(u0 * t0 + u1 * t1 + u2 * t2, -1.0), 1.0)
    if cosine > 0.9:
        chord = math.sqrt((u0 - t0) ** 2 + (u1 - t1) ** 2 + (u2 - t2) ** 2)
        return 2.0 * math.asin(min(0.5 * chord, 1.0))
    return math.acos(cosine)


def _work(n, m):  # noqa: ANN001, ANN202
    """Scratch of one sample: q, w, p, Rt, R, T, J, difference, grad, Hess, the null basis N (n, n:
    its first n - m columns), F, J_e, LU, pivots,
    the tip value, an m x m matrix and its LU, m-vectors; for manipulability H (3, n, n) of the
    position rows, M (3, 3), dM (3, 3, n), d2M of one pair (3, 3), a 3-vector, and an n-vector and
    an n x n matrix aside; for `_least_eigenvalue` two n x n matrices, the last vectors of J's and
    J_e's Gram matrices (NaN: none yet), an n-vector and pivots; for `_null_basis` an n x n matrix
    and an n-vector; for `_clearance` a node's motion dq/dtheta (n, 3) and grad rho (n,)."""
    return (
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty(3),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty((3, 3)),
        np.empty((m, n)),
        np.empty(m),
        np.empty(n),
        np.empty((n, n)),
        np.empty((n, n)),
        np.empty(n),
        np.empty((n, n)),
        np.empty((n, n)),
        np.empty(n, dtype=np.int64),
        np.empty(m),
        np.empty((m, m)),
        np.empty((m, m)),
        np.empty(m, dtype=np.int64),
        np.empty(m),
        np.empty(m),
        np.empty((3, n, n)),
        np.empty((3, 3)),
        np.empty((3, 3, n)),
        np.empty((3, 3)),
        np.empty(3),
        np.empty(n),
        np.empty((n, n)),
        np.empty((n, n)),
        np.empty((n, n)),
        np.full(n, np.nan),
        np.full(n, np.nan),
        np.empty(n),
        np.empty(n, dtype=np.int64),
        np.empty((n, n)),
        np.empty(n),
        np.empty((n, 3)),
        np.empty(n),
    )


def _det_rows(A, B, C):  # noqa: ANN001, ANN202
    """det [A; B; C] of three rows (3,)."""
    return A[0] * (B[1] * C[2] - B[2] * C[1]) + A[1] * (B[2] * C[0] - B[0] * C[2]) + A[2] * (B[0] * C[1] - B[1] * C[0])


def _manipulability(J, w, revolute, work):  # noqa: ANN001, ANN202
    """det M, M = J_p J_p^T, its gradient into work[8] (grad) and Hessian into work[9] (hess),
    added with weight 1 to what is there: the caller weights by scaling (criteria.Manipulability)."""
    grad, hess, H, M, dM, dd, v = work[8], work[9], work[21], work[22], work[23], work[24], work[25]
    n = w.shape[0]
    for k in range(n):  # H[:, k, l] = dJ_k / dtheta_l = w_a x J_b (a = min, b = max; 0 if a slides)
        for l in range(n):  # noqa: E741
            a, b = min(k, l), max(k, l)
            r = revolute[a]
            H[0, k, l] = r * (w[a, 1] * J[2, b] - w[a, 2] * J[1, b])
            H[1, k, l] = r * (w[a, 2] * J[0, b] - w[a, 0] * J[2, b])
            H[2, k, l] = r * (w[a, 0] * J[1, b] - w[a, 1] * J[0, b])
    for a in range(3):
        for b in range(3):
            s = 0.0
            for k in range(n):
                s += J[a, k] * J[b, k]
            M[a, b] = s
            for l in range(n):  # noqa: E741
                s = 0.0
                for k in range(n):
                    s += H[a, k, l] * J[b, k] + J[a, k] * H[b, k, l]
                dM[a, b, l] = s
    for l in range(n):  # noqa: E741
        grad[l] += _det_rows(dM[0, :, l], M[1], M[2]) + _det_rows(M[0], dM[1, :, l], M[2])
        grad[l] += _det_rows(M[0], M[1], dM[2, :, l])
    for l in range(n):  # noqa: E741
        for q in range(l, n):
            for a in range(3):
                for b in range(3):
                    dd[a, b] = 0.0
            for k in range(n):  # T[:, k, l, q] = d2 J_k / dtheta_l dtheta_q (spatial.third_of) into v
                a, b = min(k, l), max(k, l)
                c = min(b, q)
                d = max(b, q)
                h0 = revolute[c] * (w[c, 1] * J[2, d] - w[c, 2] * J[1, d])  # H[:, b, q] = dJ_b / dtheta_q
                h1 = revolute[c] * (w[c, 2] * J[0, d] - w[c, 0] * J[2, d])
                h2 = revolute[c] * (w[c, 0] * J[1, d] - w[c, 1] * J[0, d])
                v[0] = revolute[a] * (w[a, 1] * h2 - w[a, 2] * h1)
                v[1] = revolute[a] * (w[a, 2] * h0 - w[a, 0] * h2)
                v[2] = revolute[a] * (w[a, 0] * h1 - w[a, 1] * h0)
                if q < a and revolute[q] == 1.0 and revolute[a] == 1.0:  # (w_q x w_a) x J_b
                    e0 = w[q, 1] * w[a, 2] - w[q, 2] * w[a, 1]
                    e1 = w[q, 2] * w[a, 0] - w[q, 0] * w[a, 2]
                    e2 = w[q, 0] * w[a, 1] - w[q, 1] * w[a, 0]
                    v[0] += e1 * J[2, b] - e2 * J[1, b]
                    v[1] += e2 * J[0, b] - e0 * J[2, b]
                    v[2] += e0 * J[1, b] - e1 * J[0, b]
                for i in range(3):
                    for j in range(3):
                        dd[i, j] += v[i] * J[j, k] + J[i, k] * v[j] + H[i, k, l] * H[j, k, q] + H[i, k, q] * H[j, k, l]
            s = _det_rows(dd[0], M[1], M[2]) + _det_rows(M[0], dd[1], M[2]) + _det_rows(M[0], M[1], dd[2])
            s += _det_rows(dM[0, :, l], dM[1, :, q], M[2]) + _det_rows(dM[0, :, q], dM[1, :, l], M[2])
            s += _det_rows(dM[0, :, l], M[1], dM[2, :, q]) + _det_rows(dM[0, :, q], M[1], dM[2, :, l])
            s += _det_rows(M[0], dM[1, :, l], dM[2, :, q]) + _det_rows(M[0], dM[1, :, q], dM[2, :, l])
            hess[l, q] += s
            if q != l:
                hess[q, l] += s
    return _det_rows(M[0], M[1], M[2])


def _clearance(t, weight, solids, vectors, q, p, w, work):  # noqa: ANN001, ANN202
    """weight g of clearance term t (criteria.ObstacleClearance: the Gauss nodes x of each
    listed link, rho their squared distance to the core), weight grad g and weight Hess g added into
    work[8], work[9]. A node of link k moves with joints l < k: dx_l = w_l x (x - q_l), and
    d2x_lm = w_l x dx_m for l <= m (the chain is revolute: encode refuses a prismatic joint)."""
    grad, hess, dx, gr = work[8], work[9], work[36], work[37]
    n = w.shape[0]
    core, count = solids[t, 0], int(solids[t, 7])
    a0, a1, a2, b0, b1, b2 = solids[t, 1], solids[t, 2], solids[t, 3], solids[t, 4], solids[t, 5], solids[t, 6]
    d0, d1, d2 = b0 - a0, b1 - a1, b2 - a2  # the segment's direction (core 2)
    length2 = max(d0 * d0 + d1 * d1 + d2 * d2, TINY)
    length = math.sqrt(length2)
    total = 0.0
    for k in range(1, n + 1):
        if vectors[t, 0, k - 1] == 0.0:
            continue
        for j in range(count):
            s, wt = solids[t, SOLID_HEAD + j], weight * solids[t, SOLID_HEAD + count + j]
            f0, f1, f2 = (q[k, 0], q[k, 1], q[k, 2]) if k < n else (p[0], p[1], p[2])
            x0 = q[k - 1, 0] + s * (f0 - q[k - 1, 0])
            x1 = q[k - 1, 1] + s * (f1 - q[k - 1, 1])
            x2 = q[k - 1, 2] + s * (f2 - q[k - 1, 2])
            e0, e1, e2 = x0 - a0, x1 - a1, x2 - a2
            u0, u1, u2, projected = 0.0, 0.0, 0.0, False  # the unit direction rho does not see
            if core == 1.0:  # a line through a along the unit b
                along = e0 * b0 + e1 * b1 + e2 * b2
                e0, e1, e2 = e0 - along * b0, e1 - along * b1, e2 - along * b2
                u0, u1, u2, projected = b0, b1, b2, True
            elif core == 2.0:  # the segment from a to b: the closest point's part
                along = (e0 * d0 + e1 * d1 + e2 * d2) / length2
                along = min(max(along, 0.0), 1.0)
                if 0.0 < along < 1.0:
                    u0, u1, u2, projected = d0 / length, d1 / length, d2 / length, True
                e0, e1, e2 = e0 - along * d0, e1 - along * d1, e2 - along * d2
            rho = max(e0 * e0 + e1 * e1 + e2 * e2, TINY)
            total += wt * math.log(rho)
            for l in range(k):  # noqa: E741
                r0, r1, r2 = x0 - q[l, 0], x1 - q[l, 1], x2 - q[l, 2]
                dx[l, 0] = w[l, 1] * r2 - w[l, 2] * r1
                dx[l, 1] = w[l, 2] * r0 - w[l, 0] * r2
                dx[l, 2] = w[l, 0] * r1 - w[l, 1] * r0
                gr[l] = 2.0 * (e0 * dx[l, 0] + e1 * dx[l, 1] + e2 * dx[l, 2])
                grad[l] += wt * gr[l] / rho
            for l in range(k):  # noqa: E741
                for mm in range(l, k):
                    h = 2.0 * (dx[l, 0] * dx[mm, 0] + dx[l, 1] * dx[mm, 1] + dx[l, 2] * dx[mm, 2])
                    if projected:
                        h -= (
                            2.0
                            * (u0 * dx[l, 0] + u1 * dx[l, 1] + u2 * dx[l, 2])
                            * (u0 * dx[mm, 0] + u1 * dx[mm, 1] + u2 * dx[mm, 2])
                        )
                    c0 = w[l, 1] * dx[mm, 2] - w[l, 2] * dx[mm, 1]  # d2x = w_l x dx_m
                    c1 = w[l, 2] * dx[mm, 0] - w[l, 0] * dx[mm, 2]
                    c2 = w[l, 0] * dx[mm, 1] - w[l, 1] * dx[mm, 0]
                    h += 2.0 * (e0 * c0 + e1 * c1 + e2 * c2)
                    value = wt * (h / rho - gr[l] * gr[mm] / (rho * rho))
                    hess[l, mm] += value
                    if mm != l:
                        hess[mm, l] += value
    return total


def _criterion(theta, codes, weights, vectors, solids, J, axes, revolute, work):  # noqa: ANN001, ANN202
    """g, grad g (n,) and Hess g (n, n) into work[8], work[9] of the joint centering,
    limit-margin, manipulability and clearance terms (criteria.py)."""
    grad, hess, scratch_g, scratch_h = work[8], work[9], work[26], work[27]
    n = theta.size
    for i in range(n):
        grad[i] = 0.0
        for j in range(n):
            hess[i, j] = 0.0
    total = 0.0
    for t in range(codes.size):
        w = weights[t]
        if codes[t] == TERM_MANIPULABILITY:  # computed into grad, hess (zeroed aside) and scaled in
            for i in range(n):
                scratch_g[i] = grad[i]
                grad[i] = 0.0
                for j in range(n):
                    scratch_h[i, j] = hess[i, j]
                    hess[i, j] = 0.0
            total += w * _manipulability(J, axes, revolute, work)
            for i in range(n):
                grad[i] = scratch_g[i] + w * grad[i]
                for j in range(n):
                    hess[i, j] = scratch_h[i, j] + w * hess[i, j]
        elif codes[t] == TERM_CLEARANCE:
            total += _clearance(t, w, solids, vectors, work[0], work[2], axes, work)
        elif codes[t] == TERM_CENTERING:
            for i in range(n):
                center, width = vectors[t, 0, i], vectors[t, 1, i]
                z = (theta[i] - center) / width
                total += w * z * z
                grad[i] += w * 2.0 * (theta[i] - center) / (width * width)
                hess[i, i] += w * 2.0 / (width * width)
        else:  # TERM_LIMITS
            for i in range(n):
                low, high = vectors[t, 0, i], vectors[t, 1, i]
                if not (math.isfinite(low) and math.isfinite(high)):  # unlimited: its term is 0
                    continue
                floor = 1e-9 * (high - low)
                a = max(theta[i] - low, floor)
                b = max(high - theta[i], floor)
                total -= w * math.log(4.0 * a * b / ((high - low) * (high - low)))
                grad[i] += w * (-1.0 / a + 1.0 / b)
                hess[i, i] += w * (1.0 / (a * a) + 1.0 / (b * b))
    return total


def _null_basis(J, m, n, A, beta, B):  # noqa: ANN001, ANN202
    """B[:, :n - m]: the oriented orthonormal null basis of J (m x n) that null_basis gives, the
    last n - m columns of Q in J^T = Q R by Householder reflections as LAPACK makes them (dlarfg:
    no reflection where a column is already zero below its diagonal), the last column's sign that
    of det Q prod R_kk (det [J^T B] > 0; 1 where J loses rank). With n = m + 1, the direction of
    the cofactors of a last row below J. A (n, n) and beta (n,) are scratch. About 450 flops for a
    7-joint pose task, against about 1,000 for the n cofactor determinants it replaced."""
    for i in range(n):
        for j in range(m):
            A[i, j] = J[j, i]
    sign = 1.0
    for j in range(m):  # the reflector of column j: v = x - alpha e_j stored in A[j:, j]
        below = 0.0
        for i in range(j + 1, n):
            below += A[i, j] * A[i, j]
        if below == 0.0:  # nothing to reflect: R_jj = x_j (its sign counts; 0: J loses rank)
            beta[j] = 0.0
            sign = 0.0 if A[j, j] == 0.0 else (sign if A[j, j] > 0.0 else -sign)
            continue
        alpha = -math.copysign(math.sqrt(below + A[j, j] * A[j, j]), A[j, j])
        # R_jj = alpha times det H_j = -1: the sign of A_jj as copysign reads it (a -0.0 gives
        # alpha > 0 like any negative: `A_jj < 0` missed it and flipped N and det J_e mid-plan)
        if math.copysign(1.0, A[j, j]) < 0.0:
            sign = -sign
        A[j, j] -= alpha
        size = 0.0
        for i in range(j, n):
            size += A[i, j] * A[i, j]
        beta[j] = 2.0 / size
        for col in range(j + 1, m):
            t = 0.0
            for i in range(j, n):
                t += A[i, j] * A[i, col]
            t *= beta[j]
            for i in range(j, n):
                A[i, col] -= t * A[i, j]
    if sign == 0.0:
        sign = 1.0
    for c in range(n - m):  # B[:, c] = H_0 ... H_(m-1) e_(m+c)
        for i in range(n):
            B[i, c] = 0.0
        B[m + c, c] = 1.0
        for j in range(m - 1, -1, -1):
            t = 0.0
            for i in range(j, n):
                t += A[i, j] * B[i, c]
            t *= beta[j]
            for i in range(j, n):
                B[i, c] -= t * A[i, j]
    for i in range(n):
        B[i, n - m - 1] *= sign


def _system(c, theta, target, want_jacobian, work):  # noqa: ANN001, ANN202
    """F = [f - x; G] / scale and, when asked, J_e = [J; dG/dtheta] / scale (rows) into the work
    arrays; returns g. `c` = (origins, axes, revolute, tip, pose, scale, kind, codes, weights,
    vectors, ints, value, solids, direction)."""
    revolute, pose, scale, kind, codes, weights, vectors, ints, value = (
        c[2],
        c[4],
        c[5],
        c[6],
        c[7],
        c[8],
        c[9],
        c[10],
        c[11],
    )
    D, solids = c[13], c[12]  # (the loops below reuse the name c)
    q, w, p, Rt, R, T, J, diff, grad, hess, N, F, Je, LU, piv, _, M, MLU, mpiv, mv, mq = work[:21]
    n = theta.size
    m = _task_rows(pose)
    _frames(c, theta, q, w, p, Rt, R, T)
    for i in range(3):
        diff[i] = p[i] - target[i]
    if pose == 1:
        _rotmat(target[3], target[4], target[5], R)
        for i in range(3):
            for j in range(3):
                T[i, j] = Rt[i, 0] * R[j, 0] + Rt[i, 1] * R[j, 1] + Rt[i, 2] * R[j, 2]  # Rt R_x^T
        _rotvec(T, diff, 3)
    t0, t1, t2 = 0.0, 0.0, 0.0  # a tool axis's world direction d
    if pose == 2:
        t0, t1, t2, x1, x2 = _tool(D, Rt)
        diff[3], diff[4] = x1 - target[3], x2 - target[4]
    for i in range(m):
        F[i] = diff[i] / scale[i]
    for k in range(n):
        if revolute[k] == 1.0:
            d0, d1, d2 = p[0] - q[k, 0], p[1] - q[k, 1], p[2] - q[k, 2]
            J[0, k] = w[k, 1] * d2 - w[k, 2] * d1
            J[1, k] = w[k, 2] * d0 - w[k, 0] * d2
            J[2, k] = w[k, 0] * d1 - w[k, 1] * d0
        else:
            J[0, k], J[1, k], J[2, k] = w[k, 0], w[k, 1], w[k, 2]
        if pose == 1:
            for i in range(3):
                J[3 + i, k] = w[k, i] * revolute[k]
        elif pose == 2:  # d(b_i . d) / dtheta_k = b_i . (w_k x d) (0 for a sliding joint)
            e0 = (w[k, 1] * t2 - w[k, 2] * t1) * revolute[k]
            e1 = (w[k, 2] * t0 - w[k, 0] * t2) * revolute[k]
            e2 = (w[k, 0] * t1 - w[k, 1] * t0) * revolute[k]
            for i in range(2):
                J[3 + i, k] = D[1 + i, 0] * e0 + D[1 + i, 1] * e1 + D[1 + i, 2] * e2
    if want_jacobian:
        for i in range(m):
            for k in range(n):
                Je[i, k] = J[i, k] / scale[i]
    if kind != KIND_OPTIMAL:
        i = ints[0]
        F[m] = ((theta[i] - theta[ints[1]]) if kind == KIND_JOINT_EQUALITY else (theta[i] - value)) / scale[m]
        if want_jacobian:
            for k in range(n):
                Je[m, k] = 0.0
            Je[m, i] = 1.0 / scale[m]
            if kind == KIND_JOINT_EQUALITY:
                Je[m, ints[1]] = -1.0 / scale[m]
        return 0.0
    g = _criterion(theta, codes, weights, vectors, solids, J, w, revolute, work)
    _null_basis(J, m, n, work[34], work[35], N)
    for c in range(n - m):  # G = N^T grad g
        G = 0.0
        for i in range(n):
            G += N[i, c] * grad[i]
        F[m + c] = G / scale[m + c]
    if not want_jacobian:
        return g
    trace = 0.0
    for a in range(m):  # J J^T + ridge, and J grad g
        s = 0.0
        for k in range(n):
            s += J[a, k] * grad[k]
        mv[a] = s
        for b in range(m):
            s = 0.0
            for k in range(n):
                s += J[a, k] * J[b, k]
            M[a, b] = s
        trace += M[a, a]
    for a in range(m):
        M[a, a] += max(1e-12 * trace, TINY)
    _robust_solve(M, mv, mq, MLU, mpiv)  # the Lagrange multipliers q
    for i in range(n):  # the Lagrangian's Hessian in place: Hess g - sum_b q_b Hess f_b
        for l in range(n):  # noqa: E741
            a, b = min(i, l), max(i, l)
            if revolute[a] == 1.0:  # q_pos . (w_a x J_b)
                c0 = w[a, 1] * J[2, b] - w[a, 2] * J[1, b]
                c1 = w[a, 2] * J[0, b] - w[a, 0] * J[2, b]
                c2 = w[a, 0] * J[1, b] - w[a, 1] * J[0, b]
                hess[i, l] -= mq[0] * c0 + mq[1] * c1 + mq[2] * c2
            if pose == 1 and l < i and revolute[i] == 1.0 and revolute[l] == 1.0:  # q_ang . (w_l x w_i)
                c0 = w[l, 1] * w[i, 2] - w[l, 2] * w[i, 1]
                c1 = w[l, 2] * w[i, 0] - w[l, 0] * w[i, 2]
                c2 = w[l, 0] * w[i, 1] - w[l, 1] * w[i, 0]
                hess[i, l] -= mq[3] * c0 + mq[4] * c1 + mq[5] * c2
            if pose == 2 and revolute[a] == 1.0 and revolute[b] == 1.0:  # u . (w_a x (w_b x d))
                e0, e1, e2 = w[b, 1] * t2 - w[b, 2] * t1, w[b, 2] * t0 - w[b, 0] * t2, w[b, 0] * t1 - w[b, 1] * t0
                c0, c1, c2 = w[a, 1] * e2 - w[a, 2] * e1, w[a, 2] * e0 - w[a, 0] * e2, w[a, 0] * e1 - w[a, 1] * e0
                hess[i, l] -= (
                    (mq[3] * D[1, 0] + mq[4] * D[2, 0]) * c0
                    + (mq[3] * D[1, 1] + mq[4] * D[2, 1]) * c1
                    + (mq[3] * D[1, 2] + mq[4] * D[2, 2]) * c2
                )
    for c in range(n - m):  # dG/dtheta = N^T (Hess g - sum_b q_b Hess f_b)
        for l in range(n):  # noqa: E741
            s = 0.0
            for i in range(n):
                s += N[i, c] * hess[i, l]
            Je[m + c, l] = s / scale[m + c]
    return g


def correct(c, theta0, targets, velocity, measure, goal, iterations):  # noqa: ANN001, ANN201
    """kernel.correct for a spatial chain (the same iteration; numpy_backend.NumpyBackend.correct)."""
    count, n = theta0.shape
    m = _task_rows(c[4])
    theta = theta0.copy()
    error = np.empty(count)
    rows = count if measure else 0
    out = (
        np.empty((rows, n)),
        np.empty(rows),
        np.empty(rows),
        np.empty(rows),
        np.empty(rows),
        np.empty(rows),
        np.empty((rows, m)),
        np.empty(rows),
        np.empty(rows),
    )
    for chunk in prange((count + CHUNK - 1) // CHUNK):  # fixed chunks: the same answers anywhere
        lo = chunk * CHUNK
        _correct_range(
            c, lo, min(count, lo + CHUNK), theta0, theta, error, targets, velocity, measure, out, goal, iterations
        )
    return theta, error, out


def _correct_range(c, lo, hi, theta0, theta, error, targets, velocity, measure, out, goal, iterations):  # noqa: ANN001, ANN202, E501
    n = theta0.shape[1]
    m = _task_rows(c[4])
    work = _work(n, m)
    F, Je, LU, piv = work[11], work[12], work[13], work[14]
    step, rhs, speed, speed_rhs = np.empty(n), np.empty(n), np.empty(n), np.zeros(n)
    shift = np.zeros(n)
    for k in range(lo, hi):
        x = theta[k]
        for i in range(n):
            x[i] += shift[i]
        previous = np.inf
        have = False
        iteration = 0
        g = 0.0
        current = False
        while iteration < iterations:
            refresh = measure or not have or iteration >= 3
            g = _system(c, x, targets[k], refresh, work)
            current = True
            have = have or refresh
            worst = 0.0
            for i in range(n):
                worst = max(worst, abs(F[i]))
            error[k] = worst
            if worst < goal:
                break
            if not refresh and worst > 1e-3 * previous:
                have = False
                continue
            for i in range(n):
                rhs[i] = -F[i]
            _robust_solve(Je, rhs, step, LU, piv)
            size = 0.0
            for i in range(n):
                size += step[i] * step[i]
            factor = min(1.0, 0.5 / max(math.sqrt(size), TINY))
            for i in range(n):
                x[i] += step[i] * factor
            current = False
            previous = worst
            iteration += 1
        if measure:
            if not current:
                g = _system(c, x, targets[k], True, work)
            _record(k, g, c, work, velocity, out, speed, speed_rhs)
        size = 0.0
        for i in range(n):
            shift[i] = x[i] - theta0[k, i]
            size = max(size, abs(shift[i]))
        if not (error[k] < goal and size < SHIFT):
            for i in range(n):
                shift[i] = 0.0


def _record(k, g, c, work, velocity, out, x, rhs):  # noqa: ANN001, ANN202
    """Sample k's diagnostics into `out` from the work arrays at its configuration (x, rhs scratch)."""
    pose, scale, reach = c[4], c[5], c[5][0]
    p, Rt, diff, F, Je, LU, piv, tipv = work[2], work[3], work[7], work[11], work[12], work[13], work[14], work[15]
    theta_dot, residual, criterion, smin_J, smin_Je, det_Je, tip, tip_error, relative = out
    n = F.size
    m = _task_rows(pose)
    criterion[k] = g
    for i in range(3):
        tip[k, i] = p[i]
    s = diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2]
    if pose == 1:
        _rotvec(Rt, tipv, 3)
        for i in range(3):
            tip[k, 3 + i] = tipv[3 + i]
            s += (diff[3 + i] * reach) ** 2
    elif pose == 2:
        _, _, _, vx, vy = _tool(c[13], Rt)
        tip[k, 3], tip[k, 4] = vx, vy
        s += (reach * _axis_angle(c[13], vx, vy, vx - diff[3], vy - diff[4])) ** 2
    tip_error[k] = math.sqrt(s)
    s, worst = 0.0, 0.0
    for i in range(m, n):  # |G| and max_i |G_i| / scale_i
        s += (F[i] * scale[i]) ** 2
        worst = max(worst, abs(F[i]))
    residual[k] = math.sqrt(s)
    relative[k] = worst
    for i in range(n):
        rhs[i] = velocity[k, i] / scale[i] if i < m else 0.0
    det_Je[k] = _robust_solve(Je, rhs, x, LU, piv)
    for i in range(n):
        theta_dot[k, i] = x[i]
    smin_J[k] = _sigma_min(Je, m, n, work[16], True, (work[28], work[29], work[30], work[32], work[33]))
    smin_Je[k] = _sigma_min(Je, n, n, LU, False, (work[28], work[29], work[31], work[32], work[33]))


def _sigma_min(A, rows, n, gram, wide, scratch):  # noqa: ANN001, ANN202
    """Smallest singular value of A[:rows] (rows <= n columns): the square root of the least
    eigenvalue of its Gram matrix (A A^T when `wide`, else A^T A), exact to eps |A|^2 / sigma: by
    `_least_eigenvalue` (certified), else LAPACK's symmetric solver; below 1e-4 |A|, where that error
    would show, by LAPACK's SVD. `scratch` = (L, W, v, y, pivots) of size n."""
    size = rows if wide else n
    for i in range(size):
        for j in range(i + 1):
            s = 0.0
            if wide:
                for k in range(n):
                    s += A[i, k] * A[j, k]
            else:
                for k in range(rows):
                    s += A[k, i] * A[k, j]
            gram[i, j] = s
            gram[j, i] = s
    trace = 0.0
    for i in range(size):
        trace += gram[i, i]
    least = _least_eigenvalue(gram, size, trace, scratch)
    if least < 0.0:  # not certified: LAPACK's, whose vector starts the next sample's iteration
        values, vectors = np.linalg.eigh(gram[:size, :size])
        least = values[0]
        for i in range(size):
            scratch[2][i] = vectors[i, 0]
    smallest = math.sqrt(max(least, 0.0))
    if smallest < 1e-4 * math.sqrt(trace):  # near singular: the Gram matrix would square the error
        return np.linalg.svd(np.ascontiguousarray(A[:rows]))[1][-1]
    return smallest


def _cholesky_holds(G, s, shift, L):  # noqa: ANN001, ANN202
    """Whether G[:s, :s] - shift I has a Cholesky factor (is positive definite), into L."""
    for j in range(s):
        d = G[j, j] - shift
        for p in range(j):
            d -= L[j, p] * L[j, p]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, s):
            x = G[i, j]
            for p in range(j):
                x -= L[i, p] * L[j, p]
            L[i, j] = x / d
    return True


def _rayleigh(G, s, v):  # noqa: ANN001, ANN202
    """v^T G v of a unit v (s,)."""
    rho = 0.0
    for i in range(s):
        t = 0.0
        for j in range(s):
            t += G[i, j] * v[j]
        rho += v[i] * t
    return rho


def _normalize(y, s, v):  # noqa: ANN001, ANN202
    """v = y / |y|; False when y is zero or not finite."""
    norm = 0.0
    for i in range(s):
        norm += y[i] * y[i]
    norm = math.sqrt(norm)
    if not (norm > 0.0 and norm < math.inf):
        return False
    for i in range(s):
        v[i] = y[i] / norm
    return True


def _rayleigh_iteration(G, s, rho, v, y, W, LU, piv, tol):  # noqa: ANN001, ANN202
    """Rayleigh quotient iteration from the unit v (s,) and its quotient rho: (G - rho I) y = v by
    kernel's LU with partial pivoting (W and LU scratch), v = y / |y|, at most four times (cubic: two
    or three suffice); the last quotient, v its vector. A zero pivot (rho an eigenvalue to round-off,
    or G = 0) leaves y short or zero: the iteration stops there and the certificate decides."""
    for _ in range(4):
        for i in range(s):
            for j in range(s):
                W[i, j] = G[i, j] - (rho if i == j else 0.0)
        _lu_solve(W[:s, :s], v[:s], y[:s], LU[:s, :s], piv[:s])
        if not _normalize(y, s, v):
            break
        quotient = _rayleigh(G, s, v)
        done = abs(quotient - rho) <= tol
        rho = quotient
        if done:
            break
    return rho


def _least_eigenvalue(G, s, trace, scratch):  # noqa: ANN001, ANN202
    """The least eigenvalue of a symmetric positive semidefinite G[:s, :s], or -1.0 where it is not
    certified (the caller asks LAPACK). `scratch` = (L, W, v, y, pivots); v holds the vector of the
    last call (NaN: none), so along a trajectory, where G moves little from sample to sample, Rayleigh
    quotient iteration from it converges in two or three steps. Without it, or where that is not
    certified: six steps of inverse iteration by G's Cholesky factor from a fixed vector, then
    Rayleigh quotient iteration. The quotient rho is certified the least eigenvalue to
    tol = 8 s eps trace G by Sylvester's law of inertia: G - (rho - tol) I has a Cholesky factor, so
    no eigenvalue lies below rho - tol, and rho, a Rayleigh quotient, is no less than the least one.
    About 1,000 flops, against 4 us for LAPACK's on a 7 x 7 (measured)."""
    L, W, v, y, piv = scratch
    tol = 8.0 * s * 2.220446049250313e-16 * trace
    if v[0] == v[0]:
        rho = _rayleigh_iteration(G, s, _rayleigh(G, s, v), v, y, W, L, piv, tol)
        if _cholesky_holds(G, s, rho - tol, L):
            return max(rho, 0.0)
    if _cholesky_holds(G, s, 0.0, L):
        for i in range(s):
            v[i] = 1.0 + 0.125 * i
        for _ in range(6):  # y = G^-1 v by L L^T
            for i in range(s):
                t = v[i]
                for p in range(i):
                    t -= L[i, p] * y[p]
                y[i] = t / L[i, i]
            for i in range(s - 1, -1, -1):
                t = y[i]
                for p in range(i + 1, s):
                    t -= L[p, i] * y[p]
                y[i] = t / L[i, i]
            if not _normalize(y, s, v):
                break
        rho = _rayleigh_iteration(G, s, _rayleigh(G, s, v), v, y, W, L, piv, tol)
        if _cholesky_holds(G, s, rho - tol, L):
            return max(rho, 0.0)
    v[0] = math.nan
    return -1.0


def diagnose(c, theta, targets, velocity):  # noqa: ANN001, ANN201
    """kernel.diagnose for a spatial chain."""
    count, n = theta.shape
    m = _task_rows(c[4])
    theta_dot, tip = np.empty((count, n)), np.empty((count, m))
    residual, criterion, tip_error, relative = np.empty(count), np.empty(count), np.empty(count), np.empty(count)
    smin_J, smin_Je, det_Je = np.empty(count), np.empty(count), np.empty(count)
    out = (theta_dot, residual, criterion, smin_J, smin_Je, det_Je, tip, tip_error, relative)
    for chunk in prange((count + CHUNK - 1) // CHUNK):
        lo = chunk * CHUNK
        _diagnose_range(c, lo, min(count, lo + CHUNK), theta, targets, velocity, out)
    return out


def _diagnose_range(c, lo, hi, theta, targets, velocity, out):  # noqa: ANN001, ANN202
    n = theta.shape[1]
    m = _task_rows(c[4])
    work = _work(n, m)
    x, rhs = np.empty(n), np.zeros(n)
    for k in range(lo, hi):
        g = _system(c, theta[k], targets[k], True, work)
        _record(k, g, c, work, velocity, out, x, rhs)


def check(c, theta, targets):  # noqa: ANN001, ANN201
    """The verdict's per-sample measures: |f - x| and |G| / scale."""
    count = theta.shape[0]
    tip_error, relative = np.empty(count), np.empty(count)
    for chunk in prange((count + CHUNK - 1) // CHUNK):
        lo = chunk * CHUNK
        _check_range(c, lo, min(count, lo + CHUNK), theta, targets, tip_error, relative)
    return tip_error, relative


def _check_range(c, lo, hi, theta, targets, tip_error, relative):  # noqa: ANN001, ANN202
    n = theta.shape[1]
    pose, reach = c[4], c[5][0]
    m = _task_rows(pose)
    work = _work(n, m)
    F, diff = work[11], work[7]
    for k in range(lo, hi):
        _system(c, theta[k], targets[k], False, work)
        s = diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2]
        if pose == 1:
            for i in range(3):
                s += (diff[3 + i] * reach) ** 2
        elif pose == 2:
            s += (
                reach
                * _axis_angle(c[13], targets[k, 3] + diff[3], targets[k, 4] + diff[4], targets[k, 3], targets[k, 4])
            ) ** 2
        tip_error[k] = math.sqrt(s)
        worst = 0.0
        for i in range(m, n):
            worst = max(worst, abs(F[i]))
        relative[k] = worst


def system(c, theta, target):  # noqa: ANN001, ANN201
    """F (n,) and J_e (n, n), rows scaled, at one configuration."""
    n = theta.size
    m = _task_rows(c[4])
    work = _work(n, m)
    _system(c, theta, target, True, work)
    return work[11].copy(), work[12].copy()


_COMPILED = (
    "_rotvec",
    "_task_rows",
    "_tool",
    "_chart_direction",
    "_axis_angle",
    "_rotmat",
    "_frames",
    "_work",
    "_det_rows",
    "_criterion",
    "_sigma_min",
    "_cholesky_holds",
    "_rayleigh",
    "_normalize",
    "_null_basis",
)
# compiled once and called, not inlined into each driver: inlined, the drivers took minutes to compile
_CALLED = ("_manipulability", "_clearance", "_system", "_record", "_least_eigenvalue", "_rayleigh_iteration")
_RANGES = ("_correct_range", "_diagnose_range", "_check_range")
_PARALLEL = ("correct", "diagnose", "check")
_ENTRY = ("correct", "diagnose", "check", "system")
_STATE: dict[str, Any] = {}
_robust_solve: Any = None  # kernel's compiled robust LU solve, set by load()
_lu_solve: Any = None  # kernel's compiled LU solve with partial pivoting, set by load()


def load() -> dict[str, Any] | None:
    """The compiled entry points (correct, diagnose, check, system), compiled or loaded from the
    cache once per process; None without numba."""
    if "entries" in _STATE:
        return _STATE["entries"]
    shared = kernel.load()
    if shared is None:
        _STATE["entries"] = None
        return None
    import numba

    module = globals()
    module["_robust_solve"] = kernel._robust_solve  # compiled by kernel.load()
    module["_lu_solve"] = kernel._lu_solve
    for name in _CALLED:
        module[name] = numba.njit(cache=True, nogil=True)(module[name])
    for name in _COMPILED:
        module[name] = numba.njit(inline="always")(module[name])
    for name in _RANGES:
        module[name] = numba.njit(cache=True, nogil=True)(module[name])
    module["prange"] = numba.prange
    for name in _ENTRY:
        module[name] = numba.njit(cache=True, nogil=True, parallel=name in _PARALLEL)(module[name])
    _STATE["entries"] = {name: module[name] for name in _ENTRY} | {
        "solve": shared["solve"],
        "predict": shared["predict"],
    }
    return _STATE["entries"]
