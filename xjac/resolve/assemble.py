"""A Run from planned samples: joint velocities on the branch and every diagnostic, in one batched pass."""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import determinant, robust_solve, sigma_min, sigma_min_J
from xjac.problem import Problem
from xjac.redundancy.constraints import Optimal, extended_jacobian, residual
from xjac.redundancy.scale import cached_row_scale
from xjac.resolve.piece import Piece
from xjac.run import Run


def assemble(
    problem: Problem,
    t: FloatArray,
    piece: Piece,
    status: str,
    events: list[Event],
    theta0: FloatArray,
    names: list[str] | None = None,
) -> Run:
    """Joint velocities on the branch and all diagnostics, in one batched pass over samples.

    J_e is evaluated once per sample and serves theta' = J_e^-1 [x'; 0], sigma_min(J_e) and det.
    """
    theta, theta_dot = np.vstack(piece.theta), np.vstack(piece.theta_dot)
    exact = np.concatenate(piece.exact)
    kin = Kinematics(problem.chain, theta)
    target, x_dot = problem.path.reference(t)
    labels = np.array(names[: t.size] if names is not None else [problem.active] * t.size)
    order = tuple(problem.constraints)
    n = problem.chain.n
    J_e = np.zeros((t.size, n, n))  # rows scaled (scale.py): units-free measures, same solutions
    residuals, criterion = np.zeros(t.size), np.zeros(t.size)
    for name in sorted(set(labels.tolist())):
        mask = labels == name
        part = Kinematics(problem.chain, theta[mask])
        constraint = problem.constraints[name]
        J_e[mask] = extended_jacobian(constraint, part) / cached_row_scale(problem.chain, constraint)[:, None]
        residuals[mask] = residual(constraint, part)
        if isinstance(constraint, Optimal):
            criterion[mask] = constraint.criterion.value(part)
    if np.any(exact):
        rhs = np.zeros(theta.shape)
        rhs[:, :2] = x_dot / problem.chain.reach
        theta_dot[exact] = robust_solve(J_e[exact], rhs[exact])
    m = {"sigma_min_J": sigma_min_J(J_e[:, :2]), "sigma_min_Je": sigma_min(J_e), "det_Je": determinant(J_e)}
    first = problem.constraints[problem.active]
    has_self_motion = problem.chain.n > 2
    extremum = (
        first.extremum(Kinematics(problem.chain, theta0)) if isinstance(first, Optimal) and has_self_motion else None
    )
    return Run(
        name=problem.name,
        method=problem.method,
        status=status,
        t=t,
        theta=theta,
        theta_dot=theta_dot,
        tip=kin.tip,
        target=target,
        tracking_error=np.linalg.norm(kin.tip - target, axis=-1),
        residual=residuals,
        criterion=criterion,
        has_criterion=any(isinstance(problem.constraints[name], Optimal) for name in set(labels.tolist())),
        sigma_min_J=m["sigma_min_J"],
        sigma_min_Je=m["sigma_min_Je"],
        det_Je=m["det_Je"],
        constraint=np.array([order.index(name) for name in labels.tolist()], dtype=int),
        constraint_names=order,
        events=tuple(events),
        extremum=extremum,
    )
