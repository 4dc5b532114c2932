"""A last check over the samples: a sign change of det J_e that continuation stepped over.

Continuation checks det J_e at its nodes; two crossings close together inside one step would
cancel out there. Every sign change between consecutive samples on the same branch that no hit
accounts for is located here by bisection in time (Newton at fixed u on the branch) and
reported as an algorithmic (or kinematic) crossing, so no singularity goes unreported.
"""

from __future__ import annotations

import functools

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint, extended_jacobian
from xjac.resolve.sampling import bisect_in_time
from xjac.run import Event, Run
from xjac.singularities.measures import kind_of, measures


def _det(problem: Problem, constraint: Constraint, theta: FloatArray) -> float:
    return float(np.linalg.det(extended_jacobian(constraint, Kinematics(problem.chain, theta))))


def missed_crossings(problem: Problem, run: Run, exact: np.ndarray) -> list[Event]:
    """Crossings of det J_e = 0 between samples that no reported hit accounts for."""
    known = [e.time for e in run.events if e.kind == "singularity"]
    names = [run.constraint_names[i] for i in run.constraint]
    sign = np.sign(run.det_Je)
    out = []
    for k in np.flatnonzero(sign[:-1] * sign[1:] < 0):
        t0, t1 = float(run.t[k]), float(run.t[k + 1])
        if not (exact[k] and exact[k + 1]) or names[k] != names[k + 1]:
            continue
        if any(t0 - (t1 - t0) <= time <= t1 + (t1 - t0) for time in known):  # within a sample of a hit
            continue
        constraint = problem.constraints[names[k]]
        score = functools.partial(_det, problem, constraint)
        time, theta = bisect_in_time(problem, constraint, t0, t1, run.theta[k], run.theta[k + 1], score, 1e-10)
        kin = Kinematics(problem.chain, theta)
        m = measures(problem.constraints[names[k]], kin)
        s_j, s_e = float(m["sigma_min_J"]), float(m["sigma_min_Je"])
        kind = kind_of(s_j, problem.settings.singularity_threshold)
        passed = problem.settings.on_singularity != "stop"
        out.append(
            Event(
                time,
                "singularity",
                (
                    f"{kind} singularity (crossing, found between samples) at t = {time:.6f} s, tip "
                    f"({kin.tip[0]:.4f}, {kin.tip[1]:.4f}), sigma_min(J) = {s_j:.3g}, sigma_min(J_e) = {s_e:.3g}, "
                    f"constraint {names[k]}" + ("; passed" if passed else "; stopped")
                ),
                {
                    "kind": kind,
                    "shape": "crossing",
                    "joints": theta.tolist(),
                    "tip": kin.tip.tolist(),
                    "sigma_min_J": s_j,
                    "sigma_min_Je": s_e,
                    "constraint": names[k],
                    "passed": passed,
                },
            )
        )
    return out
