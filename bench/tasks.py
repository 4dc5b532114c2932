"""Every shipped task, timed as a user meets it: `python -m bench.tasks [NAME ...]`.

For each task of tasks/ (default settings, the backend `auto` chooses): the CPU time of a second
plan at the shipped rate (the first one warms caches and, where taken, the compiled kernel), and
again at the rate that gives about MARGINAL_SAMPLES samples with the same backend; from the two,
the marginal cost of one more sample (us) and the fixed cost (s: start solve, scales, set-up); and
the denser plan with the backend `auto` takes there, per sample. CPU time of this process
(time.process_time), medians of REPEATS, so the figures hold on a loaded machine. Run it twice,
`NUMBA_NUM_THREADS=1 python -m bench.tasks` and `python -m bench.tasks`, for one core and all.
Prints one JSON object per task and a last line with the machine (CPU, BLAS), the load and the date.
The peers (pink, the Pinocchio loop) are timed by `bench.peers`.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

from xjac.numerics.backend import backend_for
from xjac.problem import Problem
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 3
MARGINAL_SAMPLES = 10_000


def _cpu(problem: Problem) -> float:
    times = []
    for _ in range(REPEATS):
        begin = time.process_time()
        plan(problem)
        times.append(time.process_time() - begin)
    return statistics.median(times)


def _backend(problem: Problem) -> str:
    return type(backend_for(problem.chain, problem.constraint, problem.settings.kernel, problem.sample_count)).__name__


def measure(path: Path) -> dict[str, object]:
    """The shipped plan as `auto` takes it; the marginal and fixed costs with that same backend
    (settings.kernel forced to it at the denser rate, where `auto` may take the other one); and the
    denser plan as `auto` takes it, its CPU per sample (what a user planning about 10,000 samples
    meets)."""
    problem = load_task(path).problem
    plan(problem)  # warm: caches, and the compiled kernel where `auto` takes it
    shipped = _cpu(problem)
    samples = problem.sample_count
    backend = _backend(problem)
    rate = problem.settings.rate * MARGINAL_SAMPLES / max(samples, 1)
    dense = replace(problem, settings=replace(problem.settings, rate=rate))
    same = replace(dense, settings=replace(dense.settings, kernel="compiled" if backend == "Compiled" else "numpy"))
    plan(same)
    many = _cpu(same)
    marginal = (many - shipped) / max(dense.sample_count - samples, 1)
    plan(dense)
    dense_cpu = _cpu(dense)
    return {
        "task": path.stem,
        "samples": samples,
        "cpu_s": shipped,
        "marginal_us_per_sample": marginal * 1e6,
        "fixed_s": max(shipped - marginal * samples, 0.0),
        "backend": backend,
        "dense_samples": dense.sample_count,
        "dense_backend": _backend(dense),
        "dense_cpu_s": dense_cpu,
        "dense_us_per_sample": 1e6 * dense_cpu / dense.sample_count,
    }


def machine() -> dict[str, object]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    blas: object = None
    try:
        from threadpoolctl import threadpool_info

        blas = [{k: i.get(k) for k in ("internal_api", "version", "num_threads")} for i in threadpool_info()]
    except ImportError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load": os.getloadavg(),
        "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "all"),
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE"),
        "blas": blas,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def main(names: list[str]) -> None:
    paths = sorted((ROOT / "tasks").glob("*.yaml"))
    for path in paths:
        if names and path.stem not in names:
            continue
        print(json.dumps(measure(path)), flush=True)
    print(json.dumps({"machine": machine()}))


if __name__ == "__main__":
    main(sys.argv[1:])
