"""Meeting points along a path (Section 4 on a URDF arm): where, on the branch the planner follows
for constraint A from the task's start, constraint B holds too, so that a switch from A to B there
is smooth (the paper's switching points, found on the path rather than over the workspace).

The path is planned with A active; G_B is sampled at every planned sample, and each sign change of
one of its rows between two samples is refined by bisection in time: at each trial time t the
branch's configuration is Newton's on [f - x(t); G_A] from the interpolated joints (kept only if it
lands within a fraction of the step, else another branch), until the interval is below TIME_TOLERANCE.
Only meeting points on the plan's own branch are found, up to where the plan stopped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.problem import Problem
from xjac.redundancy.projection import project
from xjac.resolve.planner import plan
from xjac.run import Run

TIME_TOLERANCE = 1e-9  # [s]


@dataclass(frozen=True)
class Meeting:
    """Where both constraints hold on the plan's branch: the time, joints, tip, and the residuals."""

    time: float
    joints: FloatArray
    residual_a: float  # max |G_A| there
    residual_b: float  # max |G_B| there


def _on_branch(problem: Problem, name: str, t: float, guess: FloatArray, reach: float) -> FloatArray | None:
    target = problem.path.reference(np.array([t]))[0][0]
    found, error = project(problem.chain, problem.constraints[name], target, guess[None, :], problem.settings.tolerance)
    if float(error[0]) > 10 * problem.settings.tolerance or float(np.max(np.abs(found[0] - guess))) > reach:
        return None
    return np.asarray(found[0], dtype=float)


def meetings_along(problem: Problem, a: str, b: str) -> tuple[Run, list[Meeting]]:
    """The plan with A active (its own start) and the meeting points with B on its branch."""
    run = plan(replace(problem, active=a))
    chain = problem.chain
    G_b = problem.constraints[b].value(Kinematics(chain, run.theta))  # (k, rows)
    out: list[Meeting] = []
    for k in range(len(run.t) - 1):
        for row in range(G_b.shape[1]):
            left, right = float(G_b[k, row]), float(G_b[k + 1, row])
            if left == 0.0 or np.sign(left) == np.sign(right):
                continue
            t0, t1 = float(run.t[k]), float(run.t[k + 1])
            q0, q1 = run.theta[k], run.theta[k + 1]
            reach = 0.5 * float(np.max(np.abs(q1 - q0))) + 1e-3
            theta: FloatArray | None = q0
            for _ in range(60):
                if t1 - t0 <= TIME_TOLERANCE:
                    break
                middle = 0.5 * (t0 + t1)
                w = (middle - float(run.t[k])) / (float(run.t[k + 1]) - float(run.t[k]))
                theta = _on_branch(problem, a, middle, (1 - w) * run.theta[k] + w * run.theta[k + 1], reach)
                if theta is None:
                    break
                value = float(problem.constraints[b].value(Kinematics(chain, theta))[row])
                if np.sign(value) == np.sign(left):
                    t0, q0 = middle, theta
                else:
                    t1, q1 = middle, theta
            if theta is None:
                continue
            kin = Kinematics(chain, theta)
            out.append(
                Meeting(
                    0.5 * (t0 + t1),
                    theta,
                    float(np.max(np.abs(problem.constraints[a].value(kin)))),
                    float(np.max(np.abs(problem.constraints[b].value(kin)))),
                )
            )
    return run, out
