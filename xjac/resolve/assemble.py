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
from xjac.resolve.fast import kernel_for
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
    target, x_dot = problem.path.reference(t)
    order = tuple(problem.constraints)
    index = {name: i for i, name in enumerate(order)}
    if names is None:
        labels = np.full(t.size, index[problem.active], dtype=int)
    else:
        # a plan lost at its first sample under a switching rule kept the start with no name (found
        # by the hunt): samples without one are the active constraint's until a name is known
        named = [index[name] for name in names[: t.size]]
        labels = np.array(named + [named[-1] if named else index[problem.active]] * (t.size - len(named)), dtype=int)
    n = problem.chain.n
    J_e: FloatArray | None = None  # rows scaled (scale.py): units-free measures; the numpy path's only
    residuals, criterion = np.zeros(t.size), np.zeros(t.size)
    m = {key: np.zeros(t.size) for key in ("sigma_min_J", "sigma_min_Je", "det_Je")}
    numpy = np.zeros(t.size, dtype=bool)
    tips, error, relative = np.zeros((t.size, problem.chain.m)), np.zeros(t.size), np.zeros(t.size)
    used = [int(labels[0])] if labels.size and bool(np.all(labels == labels[0])) else np.unique(labels).tolist()
    measured = piece.all_measured()  # the kernel's diagnostics from Newton's last step, when it ran alone
    single = problem.constraints[order[used[0]]] if len(used) == 1 else None
    if measured is not None and single is not None and kernel_for(problem, single) is not None:
        residuals, criterion, tips, error, relative = (
            measured.residual,
            measured.criterion,
            measured.tip,
            measured.tip_error,
            measured.relative_residual,
        )
        m = {"sigma_min_J": measured.sigma_min_J, "sigma_min_Je": measured.sigma_min_Je, "det_Je": measured.det_Je}
        theta_dot[exact] = measured.theta_dot[exact]
    todo = [] if measured is not None and single is not None and kernel_for(problem, single) is not None else used
    for code in todo:
        mask = labels == code
        constraint = problem.constraints[order[code]]
        compiled = kernel_for(problem, constraint)
        if compiled is None:
            numpy |= mask
            if J_e is None:
                J_e = np.zeros((t.size, n, n))
            part = Kinematics(problem.chain, theta[mask])
            J_e[mask] = extended_jacobian(constraint, part) / cached_row_scale(problem.chain, constraint)[:, None]
            residuals[mask] = residual(constraint, part)
            if isinstance(constraint, Optimal):
                criterion[mask] = constraint.criterion.value(part)
            continue
        found = compiled.diagnose(theta[mask], target[mask], x_dot[mask])
        residuals[mask], criterion[mask], tips[mask] = found.residual, found.criterion, found.tip
        error[mask], relative[mask] = found.tip_error, found.relative_residual
        for key in m:
            m[key][mask] = getattr(found, key)
        theta_dot[mask & exact] = found.theta_dot[exact[mask]]
    solve = exact & numpy
    if J_e is not None and np.any(solve):
        rhs = np.zeros(theta.shape)
        rhs[:, : problem.chain.m] = x_dot / problem.chain.task_scale
        theta_dot[solve] = robust_solve(J_e[solve], rhs[solve])
    if J_e is not None:
        J_n = J_e[numpy]
        m["sigma_min_J"][numpy], m["sigma_min_Je"][numpy] = sigma_min_J(J_n[:, : problem.chain.m]), sigma_min(J_n)
        m["det_Je"][numpy] = determinant(J_n)
    if np.any(numpy):  # the kernel measured tip and verdict measures for its samples only
        tips = Kinematics(problem.chain, theta).tip
        error = problem.chain.task_error(tips, target)
    if problem.chain.angular_task:  # the orientation as the angle nearest its target (whole turns apart)
        tips = target + problem.chain.task_difference(tips, target)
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
        tip=tips,
        target=target,
        tracking_error=error,
        residual=residuals,
        criterion=criterion,
        has_criterion=any(isinstance(problem.constraints[order[code]], Optimal) for code in used),
        sigma_min_J=m["sigma_min_J"],
        sigma_min_Je=m["sigma_min_Je"],
        det_Je=m["det_Je"],
        constraint=labels,
        constraint_names=order,
        events=tuple(events),
        extremum=extremum,
        relative_residual=None if np.any(numpy) else relative,
    )
