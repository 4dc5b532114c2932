"""A last check over the samples: a sign change of det J_e that continuation stepped over.

Continuation checks det J_e at its nodes; two crossings close together inside one step would
cancel out there. Every sign change between consecutive samples on the same branch that no hit
accounts for is located here by bisection in time (Newton at fixed u on the branch) and
reported as an algorithmic (or kinematic) crossing, so no singularity goes unreported.
"""

from __future__ import annotations

import numpy as np

from xjac.chain import FloatArray, Kinematics, sigma_min_J
from xjac.constraints import extended_jacobian
from xjac.continuation import Branch
from xjac.problem import Problem
from xjac.run import Event, Run
from xjac.sampling import correct
from xjac.singular import kind_of, sigma_min


def _det(problem: Problem, name: str, theta: FloatArray) -> float:
    return float(np.linalg.det(extended_jacobian(problem.constraints[name], Kinematics(problem.chain, theta))))


def _locate(
    problem: Problem, name: str, t0: float, t1: float, theta0: FloatArray, theta1: FloatArray
) -> tuple[float, FloatArray]:
    segment = problem.path.segments[int(problem.path.segment_of(np.array([t0]))[0])]
    branch = Branch(problem.chain, problem.constraints[name], segment.geometry)
    low, high, d_low, theta = t0, t1, _det(problem, name, theta0), theta0
    for _ in range(50):
        mid = 0.5 * (low + high)
        w = (mid - t0) / (t1 - t0)
        fixed, _ = correct(
            branch, ((1 - w) * theta0 + w * theta1)[None, :], np.atleast_1d(segment.parameter(np.array(mid))[0])
        )
        theta = fixed[0]
        d_mid = _det(problem, name, theta)
        if np.sign(d_mid) == np.sign(d_low):
            low, d_low = mid, d_mid
        else:
            high = mid
        if high - low < 1e-10:
            break
    return 0.5 * (low + high), theta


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
        time, theta = _locate(problem, names[k], t0, t1, run.theta[k], run.theta[k + 1])
        kin = Kinematics(problem.chain, theta)
        s_j = float(sigma_min_J(kin.J))
        s_e = float(sigma_min(extended_jacobian(problem.constraints[names[k]], kin)))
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
