"""The log writer against the plan it records, timed in one process: `python -m bench.writer`.

Plans the reference task (unit three-bar, line, sin2) at SAMPLES output samples, then writes its
log (the real streaming writer, to a temporary file), alternating plan-only and plan-plus-write
REPEATS times. Prints one JSON object per repeat and a last summary line with medians, the ratio
(plan + log) / plan, and the peak resident memory of the process.
"""

from __future__ import annotations

import json
import resource
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from bench.__main__ import reference_problem
from xjac.paths import Line, PathSegment, TipPath
from xjac.problem import Settings
from xjac.recording.writer import write_run
from xjac.resolve.planner import plan

SAMPLES = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
REPEATS = 3
RATE = 1000.0


def problem():  # noqa: ANN201
    base = reference_problem()
    line = Line(base.path.segments[0].geometry.start, base.path.segments[0].geometry.end)
    duration = (SAMPLES - 1) / RATE
    return replace(base, path=TipPath((PathSegment(line, 0.0, duration, "min_jerk"),)), settings=Settings(rate=RATE))


def main() -> None:
    p = problem()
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
                "samples": SAMPLES,
                "repeats": REPEATS,
                "plan_s": a,
                "plan_and_log_s": b,
                "ratio_plan_and_log_over_plan": b / a,
                "log_bytes": size,
                "peak_rss_mb": peak,
            }
        )
    )


if __name__ == "__main__":
    main()
