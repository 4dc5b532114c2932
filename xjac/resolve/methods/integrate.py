"""The other methods: their textbook velocity law (methods.py), integrated to the planner's accuracy.

The active constraint serves only diagnostics here; kinematic singularities are located to the
sample (these laws have no algorithmic ones).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import AT_TIME, Lost, SingularityHit, said, singularity_hit
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import sigma_min_J
from xjac.problem import Problem
from xjac.resolve.branch.passage import project_tip
from xjac.resolve.methods.methods import VELOCITIES
from xjac.resolve.piece import Piece
from xjac.singularities.measures import measures

MAX_RATE_CALLS = 200_000  # velocity-law evaluations per plan: a stiff or singular stretch stops there


def integrate(problem: Problem, theta: FloatArray, t: FloatArray) -> Piece:
    """Other methods: their textbook velocity law, integrated to the planner's accuracy.

    By default the law alone (theta' = J^+ x' for pseudoinverse, J^T (J J^T + lambda^2 I)^-1 x' for
    damped least squares, ...), integrated by DOP853 (rtol 1e-12, atol 1e-13) at the sample times, so a user
    comparing methods gets the method the name says. `settings.tip_feedback` (k [1/s]) adds the
    closed-loop term k (x - f(theta)) to x'; `settings.tip_projection` projects the tip back onto the
    path after every sample (RK4 between samples). Both are recorded in the log's settings.
    """
    chain, settings, constraint = problem.chain, problem.settings, problem.constraint
    velocity = VELOCITIES[problem.method]
    calls = [0]

    def rate(time: float, theta_now: FloatArray) -> FloatArray:
        calls[0] += 1
        if calls[0] > MAX_RATE_CALLS:
            raise _Budget
        kin = Kinematics(chain, theta_now)
        target, speed = problem.path.reference(np.array([time]))
        return velocity(
            constraint, settings, kin, speed[0] - settings.tip_feedback * chain.task_difference(kin.tip, target[0])
        )

    piece = Piece()
    try:
        thetas = (
            _projected_rk4(problem, rate, theta, t) if settings.tip_projection else _dop853(problem, rate, theta, t)
        )
    except _Budget:
        thetas = np.zeros((0, theta.size))
    if len(thetas) < t.size:
        time = float(t[len(thetas)]) if len(thetas) < t.size else float(t[-1])
        piece.events.append(
            Lost(
                time,
                said(
                    f"the {problem.method} integration could not go on at ",
                    AT_TIME,
                    " (the velocity law is too stiff or singular here); the plan stops here",
                ),
            )
        )
        piece.stopped = True
        if not len(thetas):
            thetas = theta[None, :]
    speeds = np.array([rate(float(tk), th) for tk, th in zip(t[: len(thetas)], thetas, strict=True)])
    sigma = sigma_min_J(Kinematics(chain, thetas).J / chain.task_scale[:, None])
    singular = np.flatnonzero(sigma < settings.singularity_threshold)
    if singular.size:
        k = int(singular[0])
        piece.events.append(kinematic_event(problem, float(t[k]), thetas[k], float(sigma[k])))
        if not settings.passes_singularities:
            thetas, speeds, piece.stopped = thetas[: k + 1], speeds[: k + 1], True
    piece.add(thetas, speeds)
    return piece


class _Budget(Exception):
    """The velocity law was evaluated MAX_RATE_CALLS times."""


def _dop853(
    problem: Problem, rate: Callable[[float, FloatArray], FloatArray], theta: FloatArray, t: FloatArray
) -> FloatArray:
    """DOP853 segment by segment (the reference's velocity has kinks at segment boundaries)."""
    out, here = [theta[None, :]], float(t[0])
    for segment in problem.path.segments:
        end = min(float(segment.t1), float(t[-1]))
        if end <= here:
            continue
        times = t[(t > here) & (t <= end)]
        from scipy.integrate import solve_ivp  # imported where used: ~0.5 s at start-up, needed by these methods only

        solution = solve_ivp(rate, (here, end), theta, method="DOP853", dense_output=True, rtol=1e-12, atol=1e-13)
        if solution.status != 0:
            reached = t[(t > here) & (t <= float(solution.t[-1]))]
            out.append(solution.sol(reached).T if reached.size else np.zeros((0, theta.size)))
            break
        if times.size:
            out.append(solution.sol(times).T)
        theta, here = solution.sol(end), end
    rows = np.vstack(out)
    return rows[np.all(np.isfinite(rows), axis=1).cumprod().astype(bool)]


def _projected_rk4(
    problem: Problem, rate: Callable[[float, FloatArray], FloatArray], theta: FloatArray, t: FloatArray
) -> FloatArray:
    x, _ = problem.path.reference(t)
    out = [theta]
    for k in range(t.size - 1):
        t0, dt = float(t[k]), float(t[k + 1] - t[k])
        k1 = rate(t0, theta)
        k2 = rate(t0 + 0.5 * dt, theta + 0.5 * dt * k1)
        k3 = rate(t0 + 0.5 * dt, theta + 0.5 * dt * k2)
        k4 = rate(t0 + dt, theta + dt * k3)
        theta = project_tip(problem.chain, theta + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4), x[k + 1])
        out.append(theta)
    return np.array(out)


def kinematic_event(problem: Problem, time: float, theta: FloatArray, sigma: float) -> SingularityHit:
    """A kinematic hit met while integrating (located to the sample)."""
    kin = Kinematics(problem.chain, theta)
    sigma_e = float(measures(problem.constraint, kin)["sigma_min_Je"])
    passed = problem.settings.passes_singularities
    return singularity_hit(
        time, "kinematic", "near", theta, kin.tip, sigma, sigma_e, problem.active, passed, dimension=kin.chain.dimension
    )
