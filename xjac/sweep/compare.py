"""`xjac compare`: one task planned by each method from the same start, side by side.

The start is the task's own (solved or projected onto f = x0 and G = 0, as `xjac plan` starts);
every method then begins at exactly those joints. Methods: the extended Jacobian with the task's
constraint; the pseudoinverse; gradient projection and damped least squares on the same criterion,
with the task's `settings.gain` and `settings.damping`. One row per method (ROW_FIELDS); plans run
in this process, or on Dask workers (the `sweep` extra) when more than one worker is asked for:
starting a cluster costs seconds, more than most comparisons take in one process.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import InputError
from xjac.kinematics.model import joint_name
from xjac.problem import METHODS, Initial, Problem
from xjac.redundancy.constraints import Optimal
from xjac.reporting.cyclicity import cyclicity
from xjac.reporting.plot import pyplot, save_png
from xjac.resolve.branch.start import solve_start
from xjac.resolve.planner import plan
from xjac.run import Run
from xjac.sweep.engine import local_cluster, write_table

ROW_FIELDS = (
    "method",
    "verdict",
    "status",
    "max_tracking_error",
    "max_constraint_residual",
    "criterion_mean",
    "criterion_worst",
    "drift_last_return",
    "drift_per_lap",
    "cyclic",
    "min_clearance",
    "collisions",
    "min_sigma_min_J",
    "hits",
    "max_joint_speed",
    "wall_time_s",
)


@dataclass(frozen=True)
class Comparison:
    """The rows (one per method, in the order asked), the shared start, and each run (for plots)."""

    task: str
    start: tuple[float, ...]
    rows: tuple[dict[str, Any], ...]
    runs: tuple[Run | None, ...]

    def as_dict(self) -> dict[str, Any]:
        return {"task": self.task, "start": list(self.start), "methods": [dict(row) for row in self.rows]}

    def judged(self, own: str) -> list[dict[str, Any]]:
        """The rows the exit code follows: the task's own method's, else every compared one's."""
        mine = [row for row in self.rows if row["method"] == own]
        return mine or [row for row in self.rows if row["verdict"] != "not applicable"]

    def acceptable(self, own: str) -> bool:
        """Exit 0: the task's own method (when compared; else every method compared) meets the task."""
        return all(row["verdict"] == "ok" for row in self.judged(own))

    def verdict_line(self, own: str) -> str:
        rows = self.judged(own)
        return ", ".join(f"{row['method']} {row['verdict']}" for row in rows) + (
            " (the task's method)" if any(row["method"] == own for row in rows) else ""
        )


def parse_methods(text: str | None) -> tuple[str, ...]:
    """--methods as a tuple: comma-separated names from METHODS, each once (default: all four)."""
    if text is None:
        return METHODS
    names = tuple(name.strip() for name in text.split(",") if name.strip())
    unknown = [name for name in names if name not in METHODS]
    if not names or unknown or len(set(names)) != len(names):
        raise InputError(
            [f"(command line):1:1: --methods: expected distinct names from {', '.join(METHODS)} (got {text!r})"]
        )
    return names


def row_of(problem: Problem, run: Run, seconds: float) -> dict[str, Any]:
    """One method's row: ROW_FIELDS from its run (None where a field does not apply)."""
    constraint = problem.constraint
    criterion, worst = None, None
    if isinstance(constraint, Optimal) and run.criterion.size:
        criterion = run.criterion
        worst = float(np.min(criterion) if constraint.goal == "maximize" else np.max(criterion))
    cyclic = cyclicity(problem, run.t, run.theta, list(run.events))
    returns = cyclic.get("returns") or []
    clearances = [a.min_clearance for a in run.approaches]
    return {
        "method": run.method,
        "verdict": "ok" if run.acceptable else ("stopped" if run.status != "completed" else "violations"),
        "status": run.status,
        "max_tracking_error": float(np.max(run.tracking_error)),
        "max_constraint_residual": float(np.max(run.residual)),
        "criterion_mean": None if criterion is None else float(np.mean(criterion)),
        "criterion_worst": worst,
        "drift_last_return": returns[-1]["drift_to_start"] if returns else None,
        "drift_per_lap": float(np.mean([r["drift_to_previous"] for r in returns])) if returns else None,
        "cyclic": cyclic.get("cyclic") if cyclic["closed"] else None,
        "min_clearance": min(clearances) if clearances else None,
        "collisions": sum(1 for value in clearances if value < 0),
        "min_sigma_min_J": float(np.min(run.sigma_min_J)),
        "hits": len(run.singularities),
        "max_joint_speed": float(np.max(np.abs(run.theta_dot))),
        "wall_time_s": seconds,
    }


def _skipped(method: str, why: str) -> dict[str, Any]:
    row: dict[str, Any] = dict.fromkeys(ROW_FIELDS)
    row.update(method=method, verdict="not applicable", status=why)
    return row


def plan_method(problem: Problem, method: str, start: FloatArray) -> tuple[dict[str, Any], Run | None]:
    """One method from `start`: its row and run (gradient projection needs an optimal constraint)."""
    if method == "gradient_projection" and not isinstance(problem.constraint, Optimal):
        return _skipped(method, "needs an optimal constraint"), None
    variant = replace(problem, method=method, initial=Initial(joints=np.array(start)))  # type: ignore[arg-type]
    begin = time.perf_counter()
    run = plan(variant)
    return row_of(variant, run, time.perf_counter() - begin), run


def compare(problem: Problem, task: str, methods: tuple[str, ...], workers: int | None = None) -> Comparison:
    """Every method from the task's own start; on Dask when more than one worker is asked for."""
    start, _ = solve_start(problem)
    if workers is not None and workers > 1:
        results = _on_dask(problem, methods, start, workers)
    else:
        results = [plan_method(problem, method, start) for method in methods]
    return Comparison(
        task, tuple(float(v) for v in start), tuple(r for r, _ in results), tuple(run for _, run in results)
    )


def _on_dask(
    problem: Problem, methods: tuple[str, ...], start: FloatArray, workers: int
) -> list[tuple[dict[str, Any], Run | None]]:
    from distributed import Client

    cluster = local_cluster(min(workers, len(methods)))
    client = Client(cluster)
    try:
        futures = client.map(plan_method, [problem] * len(methods), list(methods), [start] * len(methods), pure=False)
        return list(client.gather(futures))
    finally:
        client.close()
        cluster.close()


def write_comparison(comparison: Comparison, output: Path) -> None:
    """The table as CSV or Parquet (written whole, or not at all)."""
    write_table(list(comparison.rows), ROW_FIELDS, output)


def table_lines(comparison: Comparison) -> list[str]:
    """The table for a person: one line per method."""
    header = (
        "method",
        "verdict",
        "track err",
        "|G| max",
        "g mean",
        "g worst",
        "drift",
        "drift/lap",
        "sigma J",
        "hits",
        "time s",
    )

    def text(value: Any) -> str:
        if value is None:
            return "-"
        if isinstance(value, float):
            return f"{value:.3g}"
        return str(value)

    rows = [header] + [
        tuple(
            text(row[key])
            for key in (
                "method",
                "verdict",
                "max_tracking_error",
                "max_constraint_residual",
                "criterion_mean",
                "criterion_worst",
                "drift_last_return",
                "drift_per_lap",
                "min_sigma_min_J",
                "hits",
                "wall_time_s",
            )
        )
        for row in comparison.rows
    ]
    widths = [max(len(r[k]) for r in rows) for k in range(len(header))]
    return ["  ".join(cell.ljust(width) for cell, width in zip(r, widths, strict=True)).rstrip() for r in rows]


def write_plot(comparison: Comparison, problem: Problem, output: Path) -> None:
    """Joint paths of every method overlaid (one panel per joint) beside the drift at each return."""
    plt = pyplot()
    runs = [(row["method"], run) for row, run in zip(comparison.rows, comparison.runs, strict=True) if run is not None]
    n = len(comparison.start)
    figure = plt.figure(figsize=(14, 7), dpi=100)
    grid = figure.add_gridspec(n, 2, width_ratios=[1.2, 1])
    styles = ("-", "--", ":", "-.")
    for j in range(n):
        axis = figure.add_subplot(grid[j, 0])
        for k, (method, run) in enumerate(runs):
            axis.plot(run.t, run.theta[:, j], styles[k % 4], lw=1, label=method)
        axis.set_ylabel(f"{joint_name(problem.chain, j + 1) or f'theta{j + 1}'} [rad]", fontsize=7)
        axis.tick_params(labelsize=7, labelbottom=j == n - 1)
        if j == 0:
            axis.legend(fontsize=7, ncol=len(runs))
    drift = figure.add_subplot(grid[:, 1])
    for k, (method, run) in enumerate(runs):
        returns = cyclicity(problem, run.t, run.theta, list(run.events)).get("returns", [])
        laps = [r["lap"] for r in returns]
        drift.semilogy(
            laps, [max(r["drift_to_start"], 1e-17) for r in returns], styles[k % 4] + "o", ms=3, label=method
        )
    drift.set_xlabel("lap")
    drift.set_ylabel("joint drift to the start [rad] (1e-17: none)")
    drift.set_title(f"{problem.name}: the joints at each return of the tip", fontsize=9)
    drift.legend(fontsize=8)
    figure.tight_layout()
    save_png(figure, output)
