"""The log writer against the plan it records: `python -m bench.writer [SAMPLES]`.

Two measures of the reference task (unit three-bar, line, sin2) at SAMPLES output samples:
- whole process, as issue 12 states its target: `xjac plan TASK -o LOG` against `xjac plan TASK
  --no-log`, alternating, medians of REPEATS (`process_plan_and_log_over_plan`), with the peak
  resident memory of the largest child;
- in one process: `plan()` against `plan()` plus `write_run` (`ratio_plan_and_log_over_plan`),
  which leaves out start-up and so is the harsher ratio.
Prints one JSON object per repeat and a last summary line.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from xjac.problem import Problem
from xjac.recording.writer import write_run
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

SAMPLES = 100_000  # the default; `python -m bench.writer N` plans N
REPEATS = 3
RATE = 1000.0


TASK = """name: bench_reference
mechanism: {{links: [1.0, 1.0, 1.0]}}
path:
  start: [2.0, 0.5]
  profile: min_jerk
  segments:
    - {{line: {{to: [0.5, 2.0]}}, duration: {duration!r}}}
initial: {{joints: [-0.7663012599474617, 1.011279923074326, 1.011279923074326]}}
redundancy:
  method: extended_jacobian
  constraints: {{manip: {{optimal: {{criterion: {{sin2: {{}}}}, goal: maximize}}}}}}
  active: manip
settings: {{rate: {rate!r}}}
"""


def task_text(samples: int) -> str:
    return TASK.format(duration=(samples - 1) / RATE, rate=RATE)


def problem(samples: int = SAMPLES) -> Problem:
    """The reference task at `samples` samples, loaded from its YAML text as `xjac plan` loads it."""
    with tempfile.TemporaryDirectory() as folder:
        task = Path(folder) / "reference.yaml"
        task.write_text(task_text(samples))
        return load_task(task).problem


def process_ratio(samples: int, repeats: int = 5) -> dict[str, float]:
    """Whole `xjac plan` processes with and without the log, alternating; bytecode caching on."""
    script = shutil.which("xjac")
    if script is None:
        return {}
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as folder:
        task = Path(folder) / "reference.yaml"
        task.write_text(task_text(samples))
        log = str(Path(folder) / "reference.mcap")
        without, with_log = [script, "plan", str(task), "--no-log"], [script, "plan", str(task), "-o", log]
        subprocess.run(with_log, capture_output=True, env=env, check=True)  # writes the bytecode cache
        plain, logged = [], []
        for _ in range(repeats):
            for command, times in ((without, plain), (with_log, logged)):
                begin = time.perf_counter()
                subprocess.run(command, capture_output=True, env=env, check=True)
                times.append(time.perf_counter() - begin)
    a, b = statistics.median(plain), statistics.median(logged)
    return {
        "process_samples": samples,
        "process_plan_s": a,
        "process_plan_and_log_s": b,
        "process_plan_and_log_over_plan": b / a,
        "spread_process_plan_s": [min(plain), max(plain)],
        "spread_process_plan_and_log_s": [min(logged), max(logged)],
        "process_peak_rss_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0,
    }


def main() -> None:
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else SAMPLES
    p = problem(samples)
    plan_only, with_log = [], []
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "bench.mcap"
        for k in range(REPEATS):
            start = time.perf_counter()
            plan(p)
            plan_only.append(time.perf_counter() - start)
            start = time.perf_counter()
            run = plan(p)
            write_run(run, out, "bench: {}\n", {"name": "bench"}, {}, p)
            with_log.append(time.perf_counter() - start)
            print(json.dumps({"repeat": k, "plan_s": plan_only[-1], "plan_and_log_s": with_log[-1]}))
        size = out.stat().st_size
    a, b = statistics.median(plan_only), statistics.median(with_log)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(
        json.dumps(
            {
                "samples": samples,
                "repeats": REPEATS,
                "plan_s": a,
                "plan_and_log_s": b,
                "ratio_plan_and_log_over_plan": b / a,
                "log_bytes": size,
                "peak_rss_mb": peak,
                **process_ratio(samples),
            }
        )
    )


if __name__ == "__main__":
    main()
