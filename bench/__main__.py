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
from dataclasses import replace
from pathlib import Path

import numpy as np

from bench.baseline import euler_pinv_loop, sin2_condition, solve_ivp_extended, three_bar_tip
from bench.writer import process_ratio
from xjac.kinematics.chain import Chain
from xjac.numerics.kernel import available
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


def example_plan_seconds() -> dict[str, float]:
    """Median whole-process `xjac plan TASK -o LOG` of each example task, as a user's shell sees it.

    Bytecode caching is left on (PYTHONDONTWRITEBYTECODE removed from the child's environment), as
    on a user's machine; a first run after install writes the cache and is not counted."""
    import os
    import tempfile
    from pathlib import Path

    script = shutil.which("xjac")
    if script is None:
        return {}
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    out: dict[str, float] = {}
    tasks = sorted((Path(__file__).resolve().parent.parent / "tasks").glob("*.yaml"))
    with tempfile.TemporaryDirectory() as folder:
        log = str(Path(folder) / "run.mcap")
        for task in tasks:
            subprocess.run([script, "plan", str(task), "-o", log], capture_output=True, env=env)
            times = []
            for _ in range(5):
                begin = time.perf_counter()
                subprocess.run([script, "plan", str(task), "-o", log], capture_output=True, env=env)
                times.append(time.perf_counter() - begin)
            out[task.stem] = statistics.median(times)
    return out


KERNEL_LOAD = """
import time
from dataclasses import replace
from bench.__main__ import reference_problem
from xjac.resolve.planner import plan
p = reference_problem()
p = replace(p, settings=replace(p.settings, kernel="compiled"))
begin = time.perf_counter(); plan(p); first = time.perf_counter() - begin
begin = time.perf_counter(); plan(p); again = time.perf_counter() - begin
print(first - again)
"""


def kernel_load_seconds() -> float | None:
    """What a process pays once to import numba and load the cached kernel (median of 3 processes)."""
    if not available():
        return None
    root = str(Path(__file__).resolve().parent.parent)
    times = [
        float(
            subprocess.run(
                [sys.executable, "-c", KERNEL_LOAD], capture_output=True, text=True, cwd=root, check=True
            ).stdout
        )
        for _ in range(3)
    ]
    return statistics.median(times)


def _median_seconds(job, repeats: int = 5) -> float:  # noqa: ANN001
    times = []
    for _ in range(repeats):
        begin = time.perf_counter()
        job()
        times.append(time.perf_counter() - begin)
    return statistics.median(times)


def _interleaved(first, second, repeats: int = 7) -> tuple[float, float]:  # noqa: ANN001
    """Medians of two jobs timed alternately (machine noise hits both alike)."""
    a, b = [], []
    for _ in range(repeats):
        for job, times in ((first, a), (second, b)):
            begin = time.perf_counter()
            job()
            times.append(time.perf_counter() - begin)
    return statistics.median(a), statistics.median(b)


def scaling() -> dict[str, float]:
    """Per-sample cost at n = 20 against n = 3, 100 obstacles against none, initial.auto at n = 20."""
    from dataclasses import replace

    from xjac.obstacles.disks import Disk
    from xjac.redundancy.criteria import JointCentering

    def chain_problem(n: int) -> Problem:
        links = np.full(n, 3.0 / n)
        start = np.full(n, 0.35)
        x0 = Chain(links)
        from xjac.kinematics.chain import fk

        tip = fk(x0, start)
        line = Line(tip, tip + np.array([-0.3, 0.2]))
        return Problem(
            name=f"n{n}",
            chain=x0,
            path=TipPath((PathSegment(line, 0.0, 0.999, "min_jerk"),)),
            constraints={"center": Optimal(JointCentering(np.full(n, 0.35), np.ones(n)), "minimize")},
            active="center",
            initial=Initial(joints=start),
            settings=Settings(rate=RATE),
        )

    n3, n20 = chain_problem(3), chain_problem(20)
    plan(n3), plan(n20)
    per_3, per_20 = (seconds / 1000 for seconds in _interleaved(lambda: plan(n3), lambda: plan(n20)))
    auto = replace(n20, initial=Initial(guess=None))
    auto_s = _median_seconds(lambda: plan(replace(auto, path=replace(n20.path))), 1)
    base = reference_problem()
    rng = np.random.default_rng(1)
    far = [Disk(f"d{k}", np.array([8.0 + rng.uniform(0, 5), rng.uniform(-5, 5)]), 0.1) for k in range(100)]
    crowded = replace(base, obstacles=tuple(far))
    plan(crowded)
    none_s, crowded_s = _interleaved(lambda: plan(base), lambda: plan(crowded))
    return {
        "per_sample_n3_s": per_3,
        "per_sample_n20_s": per_20,
        "n20_over_n3_per_sample": per_20 / per_3,
        "initial_auto_n20_s": auto_s,
        "obstacles100_over_none": crowded_s / none_s,
    }


def _break_even(numpy_s: float, compiled_s: float | None) -> dict[str, float | None]:
    load = kernel_load_seconds() if compiled_s is not None else None
    if load is None or compiled_s is None or numpy_s <= compiled_s:
        return {"kernel_load_s": load}
    saved_per_sample = (numpy_s - compiled_s) / SAMPLES
    return {"kernel_load_s": load, "kernel_break_even_samples": load / saved_per_sample}


def _examples() -> dict[str, object]:
    seconds = example_plan_seconds()
    if not seconds:
        return {}
    timed = {k: v for k, v in seconds.items() if k != "switch_timed"}  # retiming imports toppra: said apart
    return {
        "plan_example_s": seconds,
        "plan_example_max_s": max(timed.values()),
        "plan_example_median_s": statistics.median(timed.values()),
    }


def main() -> None:
    problem = reference_problem()
    compiled = replace(problem, settings=replace(problem.settings, kernel="compiled")) if available() else None
    numpy_path = replace(problem, settings=replace(problem.settings, kernel="numpy"))
    t = sample_times(problem.path.duration, RATE)
    target, x_dot = problem.path.reference(t)
    plan(numpy_path)  # warm caches and imports
    if compiled is not None:
        plan(compiled)  # compiles the kernel on a first run, loads it from the cache on later ones
    xjac_times, numpy_times, baseline_times, ivp_times = [], [], [], []

    def reference_velocity(time_now: float) -> np.ndarray:
        return problem.path.reference(np.array([time_now]))[1][0]

    for _ in range(REPEATS):
        if compiled is not None:
            begin = time.perf_counter()
            run = plan(compiled)
            xjac_times.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        run_numpy = plan(numpy_path)
        numpy_times.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        theta = euler_pinv_loop(START, t, x_dot)
        baseline_times.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        ivp = solve_ivp_extended(START, t, reference_velocity)
        ivp_times.append(time.perf_counter() - begin)
        print(
            json.dumps(
                {
                    "repeat": len(numpy_times),
                    "xjac_s": xjac_times[-1] if xjac_times else None,
                    "xjac_numpy_s": numpy_times[-1],
                    "baseline_s": baseline_times[-1],
                    "solve_ivp_s": ivp_times[-1],
                }
            )
        )
    if compiled is None:  # without the `fast` extra, the numpy path is xjac
        xjac_times, run = numpy_times, run_numpy
    scaled = scaling()  # in-process ratios first, before the subprocess-heavy measures below
    xjac_s, baseline_s = statistics.median(xjac_times), statistics.median(baseline_times)
    ivp_s, numpy_s = statistics.median(ivp_times), statistics.median(numpy_times)
    summary = {
        "samples": run.samples,
        "repeats": REPEATS,
        "xjac_s": xjac_s,
        "baseline_s": baseline_s,
        "ratio": baseline_s / xjac_s,
        "euler_pinv_over_xjac": baseline_s / xjac_s,
        "solve_ivp_s": ivp_s,
        "solve_ivp_over_xjac": ivp_s / xjac_s,
        "kernel": "compiled" if compiled is not None else "numpy",
        "xjac_numpy_s": numpy_s,
        "euler_pinv_over_xjac_numpy": baseline_s / numpy_s,
        "solve_ivp_over_xjac_numpy": ivp_s / numpy_s,
        "numpy_over_compiled": numpy_s / xjac_s,
        "compiled_matches_numpy": float(np.max(np.abs(run.theta - run_numpy.theta))),
        **_break_even(numpy_s, xjac_s if compiled is not None else None),
        "spread_xjac_numpy_s": [min(numpy_times), max(numpy_times)],
        "solve_ivp_tip_error": float(np.max(np.linalg.norm([three_bar_tip(th) for th in ivp] - target, axis=-1))),
        "solve_ivp_constraint_residual": float(max(abs(sin2_condition(th)[0]) for th in ivp)),
        "spread_xjac_s": [min(xjac_times), max(xjac_times)],
        "spread_euler_pinv_s": [min(baseline_times), max(baseline_times)],
        "spread_solve_ivp_s": [min(ivp_times), max(ivp_times)],
        "xjac_tip_error": float(np.max(run.tracking_error)),
        "xjac_constraint_residual": float(np.max(run.residual)),
        "baseline_tip_error": float(np.linalg.norm(three_bar_tip(theta[-1]) - target[-1])),
        "xjac_help_s": help_seconds(),
        **_examples(),
        **process_ratio(100_000),
        **scaled,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
