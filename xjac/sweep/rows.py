"""One variant of a sweep planned in-process, summarized as one row of the results table."""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from xjac.errors import InputError, XjacError
from xjac.problem import MAX_SAMPLES, too_many_samples
from xjac.recording.writer import write_run
from xjac.resolve.planner import plan
from xjac.task.load import Marked
from xjac.task.sweep import METRICS, Variant, read_base, variant_task


@functools.lru_cache(maxsize=8)
def _base(path: str) -> Marked:
    return read_base(Path(path))


def cell(value: Any) -> Any:
    """A parameter value as a table cell: numbers and text as they are, anything else as JSON."""
    return value if isinstance(value, (int, float, str, bool)) or value is None else json.dumps(value)


def run_variant(base: str, variant: Variant, logs: str | None = None) -> dict[str, Any]:
    """Plan the variant (validated like a task file) and summarize it; never raises for a bad variant.
    With `logs`, its MCAP log is written there as `<id>.mcap` (the row's `log` names it)."""
    begin = time.perf_counter()
    row: dict[str, Any] = {"id": variant.id, **{name: cell(value) for name, value in variant.params}}
    empty = dict.fromkeys(METRICS[2:-2], None)
    try:
        task = variant_task(Path(base), _base(base), variant)
        too_many = too_many_samples(task.problem, MAX_SAMPLES, "the bound of one plan,")
        if too_many is not None:  # refused as plan refuses it, not a MemoryError row
            raise XjacError(too_many)
        run = plan(task.problem)
        if logs is not None:
            log = Path(logs) / f"{variant.id}.mcap"
            write_run(run, log, task.text, task.resolved, task.settings, task.problem, task.urdf)
            row["log"] = str(log)
    except InputError as error:
        row.update(status="invalid", exit_code=4, **empty, error=error.lines()[0])
    except XjacError as error:
        row.update(status="invalid", exit_code=4, **empty, error=str(error))
    except Exception as error:  # a bug: the row says so, the sweep goes on
        row.update(status="error", exit_code=1, **empty, error=f"{type(error).__name__}: {error}")
    else:
        hits = run.singularities
        least = min((a.min_clearance for a in run.approaches), default=None)
        row.update(
            status=run.status,
            exit_code=0 if run.acceptable else 3,
            verdict="stopped" if run.status != "completed" else ("violations" if run.violations else "ok"),
            violations=";".join(sorted({v.kind for v in run.violations})),
            hits=len(hits),
            hit_kinds=";".join(f"{h.hit_kind}/{h.shape}" for h in hits),
            first_hit_time=hits[0].time if hits else None,
            min_clearance=least,
            collision=bool(least is not None and least < 0.0),
            max_tracking_error=float(np.max(run.tracking_error)),
            max_joint_speed=float(np.max(np.abs(run.theta_dot))),
            duration=run.duration,
            error="",
        )
    row["wall_time"] = time.perf_counter() - begin
    return row
