"""xjac against the loop a Python user writes today, timed in one process.

(a) xjac: unit three-bar, tip on a straight line from (2.0, 0.5) to (0.5, 2.0), 10,000 output
    samples, extended Jacobian with `sin2` (xjac.planner.plan, diagnostics included);
(b) the baseline: explicit Euler, 10,000 steps, theta' = pinv(J) x' + (I - pinv(J) J) grad g.
Both start from the same configuration and follow the same reference. Timings are medians of
REPEATS runs, alternating (a) and (b) so that machine noise hits both alike. Also times
`xjac --help` as a user's shell sees it. Prints one JSON object per line; the last is the summary.
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
import sys
import time

import numpy as np

from bench.baseline import euler_pinv_loop, three_bar_tip
from xjac.kinematics.chain import Chain
from xjac.paths import Line, PathSegment, TipPath, sample_times
from xjac.problem import Initial, Problem, Settings
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.criteria import Sin2
from xjac.resolve.planner import plan

REPEATS = 7
SAMPLES = 10_000
RATE = 1000.0
START = np.array([-0.7663012599474617, 1.011279923074326, 1.011279923074326])  # f = (2, 0.5), G = 0


def reference_problem() -> Problem:
    line = Line(np.array([2.0, 0.5]), np.array([0.5, 2.0]))
    duration = (SAMPLES - 1) / RATE
    return Problem(
        name="bench_reference",
        chain=Chain(np.ones(3)),
        path=TipPath((PathSegment(line, 0.0, duration, "min_jerk"),)),
        constraints={"manip": Optimal(Sin2(), "maximize")},
        active="manip",
        initial=Initial(joints=START),
        settings=Settings(rate=RATE),
    )


def help_seconds() -> float | None:
    script = shutil.which("xjac")
    if script is None:
        return None
    times = []
    for _ in range(5):
        begin = time.perf_counter()
        subprocess.run([script, "--help"], capture_output=True, check=True)
        times.append(time.perf_counter() - begin)
    return statistics.median(times)


def main() -> None:
    problem = reference_problem()
    t = sample_times(problem.path.duration, RATE)
    target, x_dot = problem.path.reference(t)
    plan(problem)  # warm caches and imports
    xjac_times, baseline_times = [], []
    for _ in range(REPEATS):
        begin = time.perf_counter()
        run = plan(problem)
        xjac_times.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        theta = euler_pinv_loop(START, t, x_dot)
        baseline_times.append(time.perf_counter() - begin)
        print(json.dumps({"repeat": len(xjac_times), "xjac_s": xjac_times[-1], "baseline_s": baseline_times[-1]}))
    xjac_s, baseline_s = statistics.median(xjac_times), statistics.median(baseline_times)
    summary = {
        "samples": run.samples,
        "repeats": REPEATS,
        "xjac_s": xjac_s,
        "baseline_s": baseline_s,
        "ratio": baseline_s / xjac_s,
        "xjac_tip_error": float(np.max(run.tracking_error)),
        "xjac_constraint_residual": float(np.max(run.residual)),
        "baseline_tip_error": float(np.linalg.norm(three_bar_tip(theta[-1]) - target[-1])),
        "xjac_help_s": help_seconds(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
