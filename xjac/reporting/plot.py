"""`xjac analyze --plot`: the arm over the obstacles and path, beside time plots (matplotlib)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from xjac.atomic import atomic_output
from xjac.errors import XjacError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import joint_positions
from xjac.kinematics.linalg import sigma_min_J
from xjac.reporting.analysis import Analysis


class MissingExtra(XjacError):
    """matplotlib is not installed."""


def pyplot():  # noqa: ANN201
    """matplotlib.pyplot on the Agg backend, or a clear error when the extra is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingExtra("plots need matplotlib: pip install 'xjac[plot]'") from None
    return plt


def write_plot(analysis: Analysis, output: Path) -> None:
    """A PNG: left the workspace, right the joints and sigma_min over time."""
    report, problem, run, sigma_e = analysis.report, analysis.problem, analysis.trajectory, analysis.sigma_min_Je
    plt = pyplot()
    figure = plt.figure(figsize=(14, 7), dpi=100)
    grid = figure.add_gridspec(2, 2, width_ratios=[1.1, 1])
    space = figure.add_subplot(grid[:, 0])
    positions = joint_positions(problem.chain, run.theta)
    for k in np.linspace(0, run.t.size - 1, min(14, run.t.size)).astype(int):
        shade = 0.25 + 0.75 * k / max(run.t.size - 1, 1)
        space.plot(positions[k, :, 0], positions[k, :, 1], "-o", color=(0.2, 0.4, 0.85, shade), markersize=3)
    space.plot(run.target[:, 0], run.target[:, 1], "--", color="tab:green", label="reference path")
    for disk in problem.obstacles:
        space.add_patch(plt.Circle(tuple(disk.center), disk.radius, color="tab:red", alpha=0.5))
        space.annotate(disk.name, tuple(disk.center), ha="center")
    for hit in report["singularities"]:
        space.plot(*hit["tip"], "x", color="magenta", markersize=14, mew=3, label=f"{hit['kind']} singularity")
    reach = problem.chain.reach
    space.add_patch(plt.Circle((0, 0), reach, fill=False, ls=":", color="gray"))
    space.set_aspect("equal")
    space.set_xlim(-reach * 1.05, reach * 1.05)
    space.set_ylim(-reach * 1.05, reach * 1.05)
    space.set_title(f"{report['name']} ({report['method']}, {report['status']})")
    space.legend(loc="lower left", fontsize=8)
    joints = figure.add_subplot(grid[0, 1])
    for j in range(run.theta.shape[1]):
        joints.plot(run.t, run.theta[:, j], label=f"theta{j + 1}")
    joints.set_ylabel("joint angle [rad]")
    joints.legend(fontsize=8)
    sigma = figure.add_subplot(grid[1, 1], sharex=joints)
    sigma.semilogy(run.t, np.maximum(sigma_min_J(Kinematics(problem.chain, run.theta).J), 1e-16), label="sigma_min(J)")
    sigma.semilogy(run.t, np.maximum(sigma_e, 1e-16), label="sigma_min(J_e)")
    for hit in report["singularities"]:
        for axis in (joints, sigma):
            axis.axvline(hit["time"], color="magenta", ls="--")
    sigma.set_xlabel("t [s]")
    sigma.legend(fontsize=8)
    figure.tight_layout()
    try:
        with atomic_output(output) as stream:
            figure.savefig(stream, format="png")
    finally:
        plt.close(figure)
