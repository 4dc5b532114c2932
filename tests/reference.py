"""An independent reference planner, written from the paper alone and sharing no code with xjac.

theta' = J_e^-1 [x'(t); 0] (eq. 3.4) integrated by scipy's DOP853 at rtol = atol = 1e-12, each
sample then projected by Newton onto f(theta) = x(t), G(theta) = 0. Singularities are found by
its own scans: a terminal event where det J_e = 0 (a crossing or a fold; at a fold the solution
ends), and a local minimum of sigma_min(J) below the threshold (a kinematic singularity the
branch touches). Gradients are fourth-order central differences; the optimality condition is
G = W(theta)^T grad g with W an orthonormal basis of null(J) built by Gram-Schmidt from the
projections of fixed coordinate vectors (another basis than xjac's: the same zero set).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

H = 1e-3  # step of the fourth-order central differences


def fk(links: np.ndarray, theta: np.ndarray) -> np.ndarray:
    phi = np.cumsum(theta, axis=-1)
    return np.stack([np.sum(links * np.cos(phi), -1), np.sum(links * np.sin(phi), -1)], -1)


def jac(links: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """df/dtheta for theta of shape (..., n): (..., 2, n), written out from the sums."""
    phi = np.cumsum(theta, axis=-1)
    xs, ys = links * np.cos(phi), links * np.sin(phi)
    tail_x = np.flip(np.cumsum(np.flip(xs, -1), -1), -1)  # sum_{i >= k}
    tail_y = np.flip(np.cumsum(np.flip(ys, -1), -1), -1)
    return np.stack([-tail_y, tail_x], axis=-2)


def grad(f: Any, theta: np.ndarray, h: float = H) -> np.ndarray:
    """Fourth-order central differences of f (batched: f maps (m, n) to (m, ...)), new last axis."""
    n = theta.shape[-1]
    steps = np.concatenate([k * h * np.eye(n) for k in (2, 1, -1, -2)])  # (4n, n)
    values = f((theta[..., None, :] + steps).reshape(-1, n))
    values = values.reshape(theta.shape[:-1] + (4, n) + values.shape[1:])
    weights = np.array([-1.0, 8.0, -8.0, 1.0]) / (12 * h)
    out = np.tensordot(weights, np.moveaxis(values, theta.ndim - 1, 0), axes=(0, 0))  # (..., n, ...)
    return np.moveaxis(out, theta.ndim - 1, -1)


def null_frame(J: np.ndarray) -> np.ndarray:
    """An orthonormal basis W of null(J) from the SVD (its right singular vectors past the second),
    oriented so that det [J^T W] > 0: another basis than xjac's, related to it by a rotation, so the
    sign of det J_e is the same and its zero crossings are those of the paper's J_e."""
    W = np.linalg.svd(J)[2][..., 2:, :].swapaxes(-1, -2).copy()  # (..., n, n - 2)
    sign = np.sign(np.linalg.det(np.concatenate([J.swapaxes(-1, -2), W], axis=-1)))
    W[..., -1] *= np.where(sign == 0, 1.0, sign)[..., None]
    return W


def _weighted(crit: dict[str, Any], of: Any) -> np.ndarray:
    """sum over a `sum` criterion's terms of weight times `of(the term without its weight)`."""
    return sum(term["weight"] * of({k: v for k, v in term.items() if k != "weight"}) for term in crit["sum"])


@dataclass
class ReferenceTask:
    links: np.ndarray
    constraint: dict[str, Any]
    point: Any  # x(t) -> (2,)
    velocity: Any  # x'(t) -> (2,)
    duration: float
    threshold: float = 1e-3
    obstacles: dict[str, Any] | None = None  # name -> centre (2,), for obstacle_clearance
    step: float = H  # of J_e's differences of G (shorter next to an obstacle, where G bends sharply)

    def clearance(self, theta: np.ndarray, spec: dict[str, Any]) -> np.ndarray:
        """obstacle_clearance as the task format defines it: over the listed links (1-based) and
        Gauss-Legendre nodes s_j on [0, 1] with weights w_j, sum w_j log |q - c|^2, q the point at
        s_j along the link. Written from the definition: positions by cumulative sums."""
        assert self.obstacles is not None
        c = np.array(self.obstacles[spec["obstacle"]])
        x, w = np.polynomial.legendre.leggauss(spec.get("nodes", 6))
        s, w = (x + 1.0) / 2.0, w / 2.0
        phi = np.cumsum(theta, axis=-1)
        steps = self.links[..., None] * np.stack([np.cos(phi), np.sin(phi)], -1)  # (..., n, 2)
        joints = np.concatenate([np.zeros(theta.shape[:-1] + (1, 2)), np.cumsum(steps, axis=-2)], axis=-2)
        k = np.array(spec["links"])
        a, b = joints[..., k - 1, None, :], joints[..., k, None, :]  # (..., L, 1, 2)
        q = (1.0 - s[:, None]) * a + s[:, None] * b  # (..., L, S, 2)
        return np.sum(w * np.log(np.sum((q - c) ** 2, axis=-1)), axis=(-1, -2))

    def gradient(self, theta: np.ndarray, crit: dict[str, Any] | None = None) -> np.ndarray:
        """grad g at configurations (m, n): obstacle clearance's written out (its derivatives grow
        as the inverse powers of the distance, and differences of step H lost 1e-6 rad next to a
        post), the others by fourth-order differences."""
        crit = self.constraint["optimal"]["criterion"] if crit is None else crit
        if "sum" in crit:
            return _weighted(crit, lambda term: self.gradient(theta, term))
        if "obstacle_clearance" in crit:
            return self.clearance_gradient(theta, crit["obstacle_clearance"])
        return grad(lambda th: self.criterion(th, crit), theta)

    def clearance_gradient(self, theta: np.ndarray, spec: dict[str, Any]) -> np.ndarray:
        """d/dtheta_m of sum w log |q - c|^2 = sum w 2 (q - c) . dq/dtheta_m / |q - c|^2, where joint
        m turns every point after it about joint m - 1: dp_j/dtheta_m = R (p_j - p_{m-1}) for m <= j
        (R a quarter turn), 0 before; q = (1 - s) p_{k-1} + s p_k."""
        assert self.obstacles is not None
        c = np.array(self.obstacles[spec["obstacle"]])
        x, w = np.polynomial.legendre.leggauss(spec.get("nodes", 6))
        s, w = (x + 1.0) / 2.0, w / 2.0
        n = theta.shape[-1]
        phi = np.cumsum(theta, axis=-1)
        steps = self.links[..., None] * np.stack([np.cos(phi), np.sin(phi)], -1)
        p = np.concatenate([np.zeros(theta.shape[:-1] + (1, 2)), np.cumsum(steps, axis=-2)], axis=-2)  # (..., n+1, 2)
        lever = p[..., :, None, :] - p[..., None, :n, :]  # p_j - p_{m-1}: (..., n+1 [j], n [m], 2)
        turned = np.stack([-lever[..., 1], lever[..., 0]], -1)
        before = (np.arange(1, n + 1)[None, :] <= np.arange(n + 1)[:, None])[..., None]  # m <= j
        dp = np.where(before, turned, 0.0)  # (..., n+1, n, 2)
        out = np.zeros(theta.shape)
        for k in spec["links"]:
            for sj, wj in zip(s, w, strict=True):
                q = (1.0 - sj) * p[..., k - 1, :] + sj * p[..., k, :]
                dq = (1.0 - sj) * dp[..., k - 1, :, :] + sj * dp[..., k, :, :]  # (..., n, 2)
                e = q - c
                out = out + wj * 2.0 * np.einsum("...a,...ma->...m", e, dq) / np.sum(e * e, axis=-1)[..., None]
        return out

    def criterion(self, theta: np.ndarray, crit: dict[str, Any] | None = None) -> np.ndarray:
        """g at configurations (m, n) (of `crit`, or the task's criterion)."""
        crit = self.constraint["optimal"]["criterion"] if crit is None else crit
        if "sum" in crit:
            return _weighted(crit, lambda term: self.criterion(theta, term))
        if "obstacle_clearance" in crit:
            return self.clearance(theta, crit["obstacle_clearance"])
        if "sin2" in crit:
            return np.sum(np.sin(theta[..., 1:]) ** 2, axis=-1)
        if "manipulability" in crit:
            J = jac(self.links, theta)
            return np.linalg.det(J @ J.swapaxes(-1, -2))
        spec = crit["joint_centering"]
        return np.sum(((theta - np.array(spec["center"])) / np.array(spec["width"])) ** 2, axis=-1)

    def G_one(self, c: dict[str, Any], theta: np.ndarray) -> np.ndarray:
        if "joint_equality" in c:
            i, j = c["joint_equality"]["joints"]
            return (theta[..., i - 1] - theta[..., j - 1])[..., None]
        if "tip_normal_through" in c:
            p = np.array(c["tip_normal_through"]["point"])
            phi = np.sum(theta, axis=-1)
            u = np.stack([np.cos(phi), np.sin(phi)], -1)
            return np.sum((p - fk(self.links, theta)) * u, axis=-1)[..., None]
        raise AssertionError("optimal is handled by G")

    def G(self, theta: np.ndarray, frame: np.ndarray | None = None) -> np.ndarray:
        """G at configurations (m, n) -> (m, n - 2); `frame` (n, n - 2) held fixed when given."""
        c = self.constraint
        if "optimal" in c:
            J = jac(self.links, theta)
            W = null_frame(J) if frame is None else np.broadcast_to(frame, theta.shape[:-1] + frame.shape)
            g = self.gradient(theta)
            P = np.eye(theta.shape[-1]) - np.linalg.pinv(J) @ J
            return np.einsum("...ki,...kl,...l->...i", W, P, g)
        if "stack" in c:
            return np.concatenate([self.G_one(part, theta) for part in c["stack"]], axis=-1)
        return self.G_one(c, theta)

    def J_e(self, theta: np.ndarray) -> np.ndarray:
        frame = null_frame(jac(self.links, theta)) if "optimal" in self.constraint else None
        dG = grad(lambda th: self.G(th, frame), theta, self.step)
        return np.vstack([jac(self.links, theta), dG.reshape(-1, len(theta))])

    def project(self, theta: np.ndarray, t: float) -> np.ndarray:
        for _ in range(30):
            F = np.concatenate([fk(self.links, theta) - self.point(t), self.G(theta)])
            if np.max(np.abs(F)) < 1e-13 * max(1.0, float(np.sum(self.links))):
                break
            theta = theta - np.linalg.lstsq(self.J_e(theta), F, rcond=None)[0]
        return theta


MAX_CALLS = 2_000_000  # right-hand sides per integration (a check on endless crawling; a fold ends it sooner)


class ReferenceGaveUp(Exception):
    """The reference integrator could not finish within MAX_CALLS (next to a singularity it crawls)."""


@dataclass
class ReferenceRun:
    t: np.ndarray
    theta: np.ndarray
    hit_time: float | None  # first singularity
    hit_kind: str | None  # kinematic | algorithmic
    hit_shape: str | None = None  # fold (the solution ends there) | crossing (it goes on) | near (a touch)


def sigma_min_J(links: np.ndarray, theta: np.ndarray) -> float:
    return float(np.linalg.svd(jac(links, theta), compute_uv=False)[-1]) / float(np.sum(links))


def run_reference(task: ReferenceTask, theta0: np.ndarray, times: np.ndarray, budget: int = MAX_CALLS) -> ReferenceRun:
    """Integrate from theta0 over `times`; stop at the first singularity the scans find.

    det J_e's zeros are events; two within TOUCH seconds are one touch of zero (det only touches
    it at a kinematic singularity of an optimal constraint, and round-off splits the touch in two),
    which the sigma_min(J) scan then locates. Where the solver cannot go on, the branch ends: a fold.
    """
    touch = 0.02
    calls = [0]

    def rhs(t: float, theta: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] > budget:
            raise ReferenceGaveUp(f"DOP853 needed more than {budget} evaluations (stuck at t = {t:.9f} s)")
        rhs_vector = np.concatenate([task.velocity(t), np.zeros(len(theta) - 2)])
        return np.linalg.solve(task.J_e(theta), rhs_vector)

    def det_event(t: float, theta: np.ndarray) -> float:
        return float(np.linalg.det(task.J_e(theta)))

    def rank_event(t: float, theta: np.ndarray) -> float:
        """sigma_min(J) (scaled) falling to a tenth of the threshold: at a kinematic singularity the
        joint speeds blow up and DOP853's steps shrink without end, so the integration stops here
        and is treated as a stall (the scan below then locates the touch)."""
        return sigma_min_J(task.links, theta) - 0.1 * task.threshold

    rank_event.terminal = True  # type: ignore[attr-defined]
    solution = solve_ivp(
        rhs,
        (0.0, task.duration),
        theta0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
        events=[det_event, rank_event],
    )
    end = float(solution.t[-1])
    zeros = [float(t) for t in solution.t_events[0]]
    isolated = [t for t in zeros if all(abs(t - other) > touch for other in zeros if other != t)]
    hit = isolated[0] if isolated else None
    # the solver cannot go on (a fold, or a kinematic touch it cannot cross), or it was stopped next
    # to a kinematic singularity
    stalled = solution.status == -1 or len(solution.t_events[1]) > 0
    shape = None if hit is None else ("fold" if stalled and end - hit < 1e-3 else "crossing")

    def state(t: float) -> np.ndarray:
        return task.project(solution.sol(t), t)

    def sigma_at(t: float) -> float:
        return sigma_min_J(task.links, state(t))

    horizon = hit if hit is not None else (min(end + touch, task.duration) if stalled else end)
    scan = np.linspace(0.0, horizon, max(3, int(horizon / 0.01) + 1))
    sigma = np.array([sigma_at(t) for t in scan])
    for k in range(1, len(scan) - 1):
        is_minimum = sigma[k] <= min(sigma[k - 1], sigma[k + 1]) < max(sigma[k - 1], sigma[k + 1])
        if is_minimum and sigma[k] < 50 * task.threshold:
            from scipy.optimize import minimize_scalar

            fine = np.linspace(scan[k - 1], scan[k + 1], 101)
            j = int(np.argmin([sigma_at(t) for t in fine]))
            low, high = fine[max(j - 1, 0)], fine[min(j + 1, 100)]
            found = minimize_scalar(sigma_at, bounds=(low, high), method="bounded", options={"xatol": 1e-11})
            if found.fun < task.threshold and (hit is None or float(found.x) < hit):
                hit, shape = float(found.x), "near"
                break
    if stalled and (hit is None or hit > end + 1e-9):
        hit, shape = end, "fold"  # no touch explains the stall: the branch ends here, a fold
    keep = times[times <= (hit if hit is not None else task.duration) + 1e-12]
    keep = keep[keep <= end + 1e-12]
    thetas = np.array([state(t) for t in keep])
    kind = None
    if hit is not None:
        kind = "kinematic" if sigma_at(min(hit, end)) < task.threshold else "algorithmic"
    return ReferenceRun(keep, thetas, hit, kind, shape)
