"""`xjac analyze`: a report on a log from the log alone, and `xjac export` and `xjac layout` of one."""

from __future__ import annotations

import json
from pathlib import Path

from xjac.atomic import atomic_output, check_output
from xjac.commands.extras import require_extra
from xjac.commands.outcome import Outcome, Progress, quiet
from xjac.kinematics.model import joint_name
from xjac.recording.layout import layout
from xjac.recording.reader import RecordedLog, read_log
from xjac.recording.recorded import TOPICS
from xjac.reporting.analysis import analyze, problem_from_log, table_lines
from xjac.reporting.export import export
from xjac.reporting.plot import write_plot


def _read(log: Path, progress: Progress) -> RecordedLog:
    size = log.stat().st_size if log.is_file() else 0
    with progress(f"reading {log} ({size / 1e6:.3g} MB)"):
        return read_log(log, TOPICS)


def analyze_log(log: Path, plot: Path | None, progress: Progress = quiet) -> Outcome:
    """The AnalysisReport (--json) or its table; acceptable when the log is whole and its verdict ok."""
    if plot is not None:
        require_extra("matplotlib", "plot")
        check_output(plot, (log,))
    recorded = _read(log, progress)
    with progress(f"checking the trajectory of {log}"):
        result = analyze(recorded)
    if plot is not None:
        with progress(f"writing {plot}"):
            write_plot(result, plot)
    losses = tuple(f"{log}: {loss}" for loss in recorded.losses)
    acceptable = not recorded.losses and result.report["verdict"] == "ok"
    return Outcome(result.report, tuple(table_lines(result.report)), losses, acceptable)


def export_log(log: Path, output: Path, progress: Progress = quiet) -> Outcome:
    """The log's samples as a table file (.csv, .npz, .parquet); exit 3 on a damaged or forged log."""
    if output.suffix.lower() == ".parquet":
        require_extra("pyarrow", "parquet")
    check_output(output, (log,))
    recorded = _read(log, progress)
    with progress(f"writing {output}"):
        rows = export(recorded, output)
    losses = tuple(f"{log}: {loss}" for loss in recorded.losses)
    return Outcome(None, (), (*losses, f"{output}: {rows} rows"), not recorded.losses)


def layout_of_log(log: Path, output: Path) -> Outcome:
    """The Foxglove layout for the chain a log holds, written to `output`."""
    check_output(output, (log,))
    chain = problem_from_log(read_log(log, TOPICS)).chain
    n = chain.n
    labels = tuple(joint_name(chain, k + 1) or f"theta{k + 1}" for k in range(n))
    with atomic_output(output) as stream:
        stream.write((json.dumps(layout(n, labels, hasattr(chain, "frames")), indent=2) + "\n").encode())
    return Outcome(None, (), (f"{output}: layout for {n} joints",))
