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
from xjac.events import SingularityHit, singularity_hit
from xjac.kinematics.cache import Kinematics
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint, extended_jacobian
from xjac.resolve.branch.sampling import bisect_in_time
from xjac.run import Run
from xjac.singularities.measures import kind_of, measures


def _det(problem: Problem, constraint: Constraint, theta: FloatArray) -> float:
    return float(np.linalg.det(extended_jacobian(constraint, Kinematics(problem.chain, theta))))


def missed_crossings(problem: Problem, run: Run, exact: np.ndarray) -> list[SingularityHit]:
    """Crossings of det J_e = 0 between samples that no reported hit accounts for."""
    known = [e.time for e in run.singularities]
    names, labels = run.constraint_names, run.constraint
    sign = np.sign(run.det_Je)
    out = []
    for k in np.flatnonzero(sign[:-1] * sign[1:] < 0):
        t0, t1 = float(run.t[k]), float(run.t[k + 1])
        if not (exact[k] and exact[k + 1]) or labels[k] != labels[k + 1]:
            continue
        if any(t0 - (t1 - t0) <= time <= t1 + (t1 - t0) for time in known):  # within a sample of a hit
            continue
        constraint = problem.constraints[names[labels[k]]]
        score = functools.partial(_det, problem, constraint)
        time, theta = bisect_in_time(problem, constraint, t0, t1, run.theta[k], run.theta[k + 1], score, 1e-10)
        kin = Kinematics(problem.chain, theta)
        m = measures(problem.constraints[names[labels[k]]], kin)
        s_j, s_e = float(m["sigma_min_J"]), float(m["sigma_min_Je"])
        kind = kind_of(s_j, problem.settings.singularity_threshold)
        passed = problem.settings.passes_singularities
        hit = singularity_hit(
            time,
            kind,
            "crossing",
            theta,
            kin.tip,
            s_j,
            s_e,
            names[labels[k]],
            passed,
            "found between samples",
            kin.chain.dimension,
        )
        out.append(hit)
    return out
