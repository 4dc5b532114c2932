"""`xjac analyze --plot`: the arm over the obstacles and path, beside time plots (matplotlib)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from xjac.atomic import atomic_output
from xjac.errors import XjacError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import sigma_min_J
from xjac.kinematics.model import joint_name
from xjac.obstacles.disks import VIEWS, best_view, clearances, top_view
from xjac.reporting.analysis import Analysis


class MissingExtra(XjacError):
    """matplotlib is not installed."""


def _drift(axis: Any, cyclic: dict[str, Any]) -> None:
    """The joint drift at each return to the start: to the start and over the last lap [rad]."""
    returns = cyclic["returns"]
    times = [r["time"] for r in returns]
    axis.semilogy(times, [max(r["drift_to_start"], 1e-16) for r in returns], "o-", ms=3, label="drift to start")
    axis.semilogy(times, [max(r["drift_to_previous"], 1e-16) for r in returns], "s:", ms=3, label="drift over the lap")
    axis.axhline(cyclic["tolerance"], color="k", lw=0.8)
    axis.set_ylabel("drift [rad]", fontsize=8)
    axis.legend(fontsize=7, ncol=2)


def _orientation(axis: Any, chain: Any, t: np.ndarray, theta: np.ndarray, target: np.ndarray) -> None:
    """A tip orientation over time [rad]: a planar tip's angle and its target's; a pose's turn from
    its starting orientation (the angle of R(t) R(0)^T), the tool's and the target's. The legend
    gives the largest orientation error."""
    tip = np.asarray(chain.task_value(theta), dtype=float)
    if chain.angular_task:  # planar: the angles themselves, unwrapped alike
        error = np.abs(chain.task_difference(tip, target)[:, 2])
        shown_tip, shown_target = np.unwrap(tip[:, 2]), np.unwrap(target[:, 2])
        label = "tip angle"
    else:
        error = np.linalg.norm(chain.task_difference(tip, target)[:, 3:], axis=-1)
        shown_tip = np.linalg.norm(chain.task_difference(tip, np.broadcast_to(tip[0], tip.shape))[:, 3:], axis=-1)
        shown_target = np.linalg.norm(
            chain.task_difference(target, np.broadcast_to(target[0], target.shape))[:, 3:], axis=-1
        )
        label = "tool turn from start"
    axis.plot(t, shown_tip, "-", label=f"{label} (error at most {float(np.max(error)):.2g} rad)")
    axis.plot(t, shown_target, "--", label="target")
    low, high = float(min(shown_tip.min(), shown_target.min())), float(max(shown_tip.max(), shown_target.max()))
    if high - low < 0.1:  # a held orientation: its round-off is not drawn as motion
        axis.set_ylim(low - 0.05, high + 0.05)
    axis.set_ylabel("orientation [rad]", fontsize=8)
    axis.legend(fontsize=7)


def pyplot():  # noqa: ANN201
    """matplotlib.pyplot on the Agg backend, or a clear error when the extra is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingExtra("plots need matplotlib: pip install 'xjac[plot]'") from None
    return plt


STYLES = ("-", "--", ":", "-.")  # joints and obstacles drawn in turn: curves that coincide stay visible
#: events are drawn in colours outside matplotlib's default cycle (the joints' curves use that cycle)


def _fitted(space, points: np.ndarray, reach: float) -> None:  # noqa: ANN001
    """Axes fitted to the motion (10 % margin), never smaller than a fifth of the reach."""
    low, high = points.min(axis=0), points.max(axis=0)
    middle, half = 0.5 * (low + high), 0.55 * max(float(np.max(high - low)), 0.2 * reach)
    space.set_xlim(middle[0] - half, middle[0] + half)
    space.set_ylim(middle[1] - half, middle[1] + half)


def _events(report: dict, run) -> list[tuple[float, str, str]]:  # noqa: ANN001
    """(time, colour, label) of every hit, switch and violation the report names."""
    out = [(float(h["time"]), "magenta", f"{h['kind']} singularity") for h in report["singularities"]]
    out += [
        (float(s["time"]), "darkgreen", "switch" if s.get("taken") else "switch refused") for s in report["switches"]
    ]
    out += [(float(v["first_time"]), "darkorange", f"{v['kind']} ({v['where']})") for v in report["violations"]]
    return out


def save_png(figure, output: Path, dpi: int | None = None) -> None:  # noqa: ANN001
    """Write a figure as a PNG atomically (never a half-written file), then close it."""
    plt = pyplot()
    try:
        with atomic_output(output) as stream:
            figure.savefig(stream, format="png", dpi=dpi)
    finally:
        plt.close(figure)


def write_plot(analysis: Analysis, output: Path) -> None:
    """A PNG that explains the run. Left: the workspace fitted to the motion (reach circle for
    context), the arm at a few times, the whole reference path (dashed beyond what the run reached),
    obstacles, and a mark where each hit, switch and violation happened. Right, over time: joint
    angles, joint speeds (against their limits when the task has `timing`), clearance per obstacle,
    a tip orientation when the task has one, and |G| with sigma_min(J), sigma_min(J_e); the same
    events as vertical lines."""
    report, problem, run, sigma_e = analysis.report, analysis.problem, analysis.trajectory, analysis.sigma_min_Je
    plt = pyplot()
    figure = plt.figure(figsize=(14, 7), dpi=100)
    cyclic = report.get("cyclicity") or {}
    drift_panel = bool(cyclic.get("returns"))
    rows = 5 if drift_panel and problem.obstacles else 4  # without obstacles the drift takes their panel
    oriented = problem.chain.angular_task or problem.chain.m == 6  # a tip orientation: its own panel
    rows += int(oriented)
    grid = figure.add_gridspec(rows, 2, width_ratios=[1.1, 1])
    space = figure.add_subplot(grid[:, 0])
    spatial = problem.chain.joint_positions(run.theta)
    view = best_view(spatial) if problem.chain.dimension == 3 else "top"  # a spatial arm: its widest view
    keep = list(VIEWS[view])
    positions = spatial[..., keep]
    for k in np.linspace(0, run.t.size - 1, min(14, run.t.size)).astype(int):
        shade = 0.25 + 0.75 * k / max(run.t.size - 1, 1)
        space.plot(positions[k, :, 0], positions[k, :, 1], "-o", color=(0.2, 0.4, 0.85, shade), markersize=3)
    whole = problem.path.reference(np.linspace(0.0, problem.path.duration, 400))[0][:, keep]  # the tip (no orientation)
    space.plot(whole[:, 0], whole[:, 1], "--", color="tab:green", lw=1, label="reference path (not reached: dashed)")
    space.plot(run.target[:, keep[0]], run.target[:, keep[1]], "-", color="tab:green", lw=2, label="reference, reached")
    space.plot(positions[:, -1, 0], positions[:, -1, 1], ":", color="k", lw=1, label="tip")
    for name, center, radius in top_view(problem.obstacles, view):
        space.add_patch(plt.Circle(center, radius, color="tab:red", alpha=0.5))
        space.annotate(name, center, ha="center")
    events = _events(report, run)
    tips = positions[:, -1, :]
    for time, colour, label in events:
        k = min(int(np.searchsorted(run.t, time)), len(tips) - 1)
        space.plot(*tips[k], "x", color=colour, markersize=12, mew=3, label=label)
    reach = problem.chain.reach
    space.add_patch(
        plt.Circle(tuple(positions[0, 0]), reach, fill=False, ls=":", color="gray")
    )  # about the first joint
    space.set_aspect("equal")
    _fitted(space, np.vstack([positions.reshape(-1, 2), whole]), reach)
    seen = f", {view} view" if problem.chain.dimension == 3 else ""
    space.set_title(f"{report['name']} ({report['method']}, {report['status']}, verdict {report['verdict']}{seen})")
    handles, labels = space.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    space.legend(unique.values(), unique.keys(), loc="lower left", fontsize=7)
    panels = [figure.add_subplot(grid[k, 1]) for k in range(rows)]
    joints, speeds, clear, sigma = panels[0], panels[1], panels[2], panels[-1]
    n = run.theta.shape[1]
    for j in range(n):
        label = joint_name(problem.chain, j + 1) or f"theta{j + 1}"  # a URDF's joint name
        (line,) = joints.plot(run.t, run.theta[:, j], STYLES[j % 4], label=label)
        speeds.plot(run.t, np.abs(run.theta_dot[:, j]), STYLES[j % 4], label=f"|{label}'|")
        if problem.joint_limits is not None:  # each joint's limits in its colour, thin and dotted
            for bound in problem.joint_limits[j]:
                if np.isfinite(bound):
                    joints.axhline(float(bound), color=line.get_color(), ls=":", lw=0.7)
    joints.set_ylabel("[rad]", fontsize=8)
    joints.legend(fontsize=7, ncol=min(n, 4))
    timing = problem.timing
    if timing is not None and timing.max_joint_velocity is not None:
        for value in sorted(set(np.asarray(timing.max_joint_velocity).tolist())):
            speeds.axhline(value, color="k", lw=0.8)
    speeds.set_ylabel("[rad/s]", fontsize=8)
    if problem.obstacles:
        table = clearances(problem.chain, run.theta, problem.obstacles).min(axis=-1)  # (k, m)
        for j, disk in enumerate(problem.obstacles):
            clear.plot(run.t, table[:, j], STYLES[j % 4], label=f"clearance {disk.name}")
        clear.axhline(problem.settings.clearance_margin, color="tab:red", lw=0.8)
        clear.legend(fontsize=7)
    elif not drift_panel:
        clear.text(0.5, 0.5, "no obstacles", ha="center", va="center", transform=clear.transAxes, fontsize=8)
    if problem.obstacles or not drift_panel:
        clear.set_ylabel("clearance", fontsize=8)
    if drift_panel:
        _drift(panels[3] if problem.obstacles else clear, cyclic)
    if oriented:
        _orientation(panels[-2], problem.chain, run.t, run.theta, run.target)
    residual = np.array(analysis.residual) if analysis.residual is not None else np.zeros(run.t.size)
    sigma.semilogy(
        run.t, np.maximum(sigma_min_J(Kinematics(problem.chain, run.theta).J) / reach, 1e-16), "-", label="sigma_min(J)"
    )
    sigma.semilogy(run.t, np.maximum(sigma_e, 1e-16), "--", label="sigma_min(J_e)")
    sigma.semilogy(run.t, np.maximum(residual, 1e-16), ":", label="|G|")
    sigma.set_xlabel("t [s]")
    sigma.legend(fontsize=7, ncol=3)
    for time, colour, _ in events:
        for axis in panels:
            axis.axvline(time, color=colour, ls="--", lw=0.8)
    for axis in panels[:-1]:
        axis.tick_params(labelbottom=False)
    end = max([float(run.t[-1])] + [time for time, _, _ in events])  # a stop's hit lies past the last sample
    if end > run.t[0]:  # one time axis for all (an empty panel with only an event line centred it there)
        margin = 0.01 * (end - float(run.t[0]))
        for axis in panels:
            axis.set_xlim(float(run.t[0]), end + margin)
    figure.tight_layout()
    save_png(figure, output)
