"""`xjac sweep` (every variant of a task on Dask, one row each) and `xjac compare` (every method
from one start, one table)."""

from __future__ import annotations

from pathlib import Path

from xjac.atomic import check_output
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Advance, Outcome, Progress, ignore, quiet
from xjac.errors import InputError
from xjac.problem import MAX_SAMPLES, too_many_samples
from xjac.sweep.compare import compare, parse_methods, table_lines, write_comparison, write_plot
from xjac.sweep.engine import check_scheduler, run_sweep
from xjac.sweep.plot import check_column, write_map
from xjac.task.entry import load_task
from xjac.task.sweep import load_sweep


def sweep_file(
    file: Path,
    output: Path | None,
    workers: int | None,
    scheduler: str | None,
    plot: Path | None,
    column: str,
    logs: Path | None,
    advance: Advance = ignore,
) -> Outcome:
    """Plan every variant into the table (resumable); acceptable when none was invalid or failed."""
    require_extra("distributed", "sweep")
    if output is not None and output.suffix.lower() == ".parquet":
        require_extra("pyarrow", "sweep")
    if plot is not None:
        require_extra("matplotlib", "plot")
        check_column(column)
    if scheduler is not None:
        check_scheduler(scheduler)
    loaded = load_sweep(file)
    target = output or Path(f"{loaded.name}.csv")
    notes: list[str] = []
    table = run_sweep(loaded, target, workers, scheduler, advance, logs, notes)
    if plot is not None:
        write_map(table, loaded.fields, column, plot)
    failed = sum(1 for row in table if row["exit_code"] in (1, 4))
    flagged = sum(1 for row in table if row["exit_code"] == 3)
    summary = {
        "sweep": str(file),
        "output": str(target),
        "variants": len(table),
        "ok": len(table) - failed - flagged,
        "stopped_or_violations": flagged,
        "failed": failed,
    }
    line = (
        f"{target}: {len(table)} variants: {len(table) - failed - flagged} ok, {flagged} stopped or with violations "
        f"(exit 3 as a task), {failed} invalid or failed"
    )
    return Outcome(summary, (), (*notes, line), not failed)


def compare_methods(
    task: Path,
    methods: str | None,
    output: Path | None,
    plot: Path | None,
    workers: int | None,
    progress: Progress = quiet,
) -> Outcome:
    """Each method's row from the task's own start; acceptable when the task's own method's is."""
    if plot is not None:
        require_extra("matplotlib", "plot")
    if output is not None and output.suffix.lower() == ".parquet":
        require_extra("pyarrow", "parquet")
    if (workers or 1) > 1:
        require_extra("distributed", "sweep")
    chosen = parse_methods(methods)
    if output is not None and output.suffix.lower() not in (".csv", ".parquet"):
        raise InputError([f"(command line):1:1: -o: {output.name!r}: expected a .csv or .parquet file"])
    loaded = load_task(task)
    for target in (output, plot):
        if target is not None:
            check_output(target, loaded.inputs)
    problem = loaded.problem
    too_many = too_many_samples(problem, MAX_SAMPLES, "the bound of one plan,")
    if too_many is not None:  # each method is one plan: four such would not fit either
        raise InputError([f"{loaded.locate(('settings', 'rate'))}: {too_many}"])
    with progress(f"comparing {len(chosen)} methods on {problem.name}"):
        result = compare(problem, str(task), chosen, workers)
    if output is not None:
        write_comparison(result, output)
    if plot is not None:
        write_plot(result, problem, plot)
    message = f"{task}: {result.verdict_line(problem.method)}"
    return Outcome(result.as_dict(), tuple(table_lines(result)), (message,), result.acceptable(problem.method))
