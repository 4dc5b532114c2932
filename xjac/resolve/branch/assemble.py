"""A Run from planned samples: joint velocities on the branch and every diagnostic, in one batched pass."""

from __future__ import annotations

import numpy as np

from xjac.arrays import FloatArray
from xjac.events import Event
from xjac.kinematics.cache import Kinematics
from xjac.numerics.diagnostics import Diagnostics
from xjac.problem import Problem
from xjac.redundancy.constraints import Optimal
from xjac.resolve.branch.backends import backend_of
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
    exact = np.concatenate(piece.exact).astype(bool)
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
    measured = piece.all_measured()  # the backend's diagnostics from Newton's last step, when it ran alone
    if measured is None or bool(np.any(labels != labels[:1])):  # several constraints: each its own backend
        measured = _diagnosed(problem, theta, target, x_dot, labels, order)
    theta_dot[exact] = measured.theta_dot[exact]
    tips = measured.tip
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
        tracking_error=measured.tip_error,
        residual=measured.residual,
        criterion=measured.criterion,
        has_criterion=any(isinstance(problem.constraints[order[code]], Optimal) for code in np.unique(labels).tolist()),
        sigma_min_J=measured.sigma_min_J,
        sigma_min_Je=measured.sigma_min_Je,
        det_Je=measured.det_Je,
        constraint=labels,
        constraint_names=order,
        events=tuple(events),
        extremum=extremum,
        relative_residual=measured.relative_residual,
    )


def _diagnosed(
    problem: Problem,
    theta: FloatArray,
    target: FloatArray,
    x_dot: FloatArray,
    labels: np.ndarray,
    order: tuple[str, ...],
) -> Diagnostics:
    """Every sample's Diagnostics from the backend of its own constraint (labels index order)."""
    k, n, m = len(theta), problem.chain.n, problem.chain.m
    parts = {
        name: np.zeros((k, n) if name == "theta_dot" else (k, m) if name == "tip" else k)
        for name in Diagnostics._fields
    }
    for code in np.unique(labels).tolist():
        mask = labels == code
        found = backend_of(problem, problem.constraints[order[code]]).diagnose(theta[mask], target[mask], x_dot[mask])
        for name, values in zip(Diagnostics._fields, found, strict=True):
            parts[name][mask] = values
    return Diagnostics(**parts)
