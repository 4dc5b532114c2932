"""Run a sweep on Dask: a LocalCluster (one process per core) or an existing scheduler, same code.

Rows are journaled as they arrive (`OUTPUT.journal`, one JSON object per line, flushed), so an
interrupted sweep resumes where it stopped; the table itself is written at the end, atomically,
ordered by variant id, so it is the same for any number of workers (only `wall_time` differs).
"""

from __future__ import annotations

import csv
import io
import itertools
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any, BinaryIO

from xjac.atomic import atomic_output, check_output
from xjac.errors import InputError, option_error
from xjac.sweep.journal import append_row, binding, journal_of, opened, urdf_files
from xjac.sweep.rows import METRICS, run_variant
from xjac.task.sweep import Sweep

FORMATS = (".csv", ".parquet")
#: Variants in flight per worker while a sweep runs
IN_FLIGHT = 4


def run_sweep(
    sweep: Sweep,
    output: Path,
    workers: int | None = None,
    scheduler: str | None = None,
    on_row: Callable[[int, int], None] | None = None,
    logs: Path | None = None,
    notes: list[str] | None = None,
) -> list[dict[str, Any]]:
    """Plan every variant not yet journaled (journal.py: rows kept only when bound to these inputs
    and valid), then write the whole table; returns its rows. With `logs` (a folder, created if
    needed), every planned variant's MCAP log is written there. `notes` gets a line for a journal
    whose rows were not all trusted."""
    if output.suffix.lower() not in FORMATS:
        raise InputError([f"(command line):1:1: -o: {output.name!r}: expected a .csv or .parquet file"])
    inputs = (sweep.source, sweep.base, *urdf_files(sweep))
    journal, key = journal_of(output), binding(sweep)
    for written in (output, journal):  # the journal is removed at the end: it may be no input either
        check_output(written, inputs)
    if logs is not None:
        check_logs(logs, [variant.id for variant in sweep.variants], inputs)
    with opened(journal, sweep, key, logs is not None) as (resumed, stream):
        if notes is not None and resumed.stale:
            notes.append(
                f"{journal}: not bound to these inputs (the sweep file, base task, a URDF or xjac changed since, or it is no journal): started over"
            )
        elif notes is not None and resumed.distrusted:
            notes.append(f"{journal}: {resumed.distrusted} row(s) damaged or not this sweep's: planned again")
        rows = resumed.rows
        todo = [variant for variant in sweep.variants if variant.id not in rows]
        if logs is not None:
            logs.mkdir(parents=True, exist_ok=True)
        if todo:
            _plan_on_dask(sweep, todo, stream, key, rows, workers, scheduler, on_row, logs)
        table = [rows[variant.id] for variant in sweep.variants]
        write_table(table, ("id", *sweep.fields, *METRICS, *(("log",) if logs is not None else ())), output)
        journal.unlink(missing_ok=True)  # still locked: no other sweep reads a journal being removed
    return table


#: how long a scheduler may take to answer before `--scheduler` is given up (one line, exit 4)
SCHEDULER_TIMEOUT = 10.0
SCHEDULER_FORM = re.compile(r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.\-]*):([0-9]{1,5})")


def check_logs(logs: Path, ids: list[int], inputs: tuple[Path, ...]) -> None:
    """Refuse, before any work, a --logs that is not a folder (a file, a dangling link) or a
    variant's `<id>.mcap` there that cannot be written (a folder, an input)."""
    if logs.is_symlink() and not logs.exists():
        raise option_error("--logs", f"{logs}: is a link to nothing (expected a folder, created if absent)")
    if logs.exists() and not logs.is_dir():
        raise option_error("--logs", f"{logs}: is not a folder (expected a folder, created if absent)")
    if logs.is_dir():
        for k in ids:
            check_output(logs / f"{k}.mcap", inputs)


def check_scheduler(address: str, seconds: float = SCHEDULER_TIMEOUT) -> None:
    """Refuse, before any work, a --scheduler that is not tcp://HOST:PORT (or tls://) or that does
    not answer Dask's `identity` within `seconds` (a silent server held a sweep for minutes)."""
    form = SCHEDULER_FORM.fullmatch(address)
    if form is None or not 0 < int(form.group(3)) < 65536:
        raise option_error("--scheduler", f"{address!r}: expected tcp://HOST:PORT or tls://HOST:PORT (port 1-65535)")
    import asyncio

    from distributed.comm import connect

    async def identity() -> object:
        comm = await asyncio.wait_for(connect(address, timeout=seconds), seconds)
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), seconds)
            return await asyncio.wait_for(comm.read(), seconds)
        finally:
            comm.abort()

    try:
        reply = asyncio.run(identity())
    except (OSError, asyncio.TimeoutError, ValueError, TypeError) as error:  # TypeError: tls:// without a TLS context
        why = str(error) or type(error).__name__
        raise option_error(
            "--scheduler", f"no Dask scheduler answered at {address} within {seconds:g} s ({why})"
        ) from None
    if not isinstance(reply, dict) or "address" not in reply:
        raise option_error("--scheduler", f"{address} answered, but not as a Dask scheduler")


def local_cluster(workers: int) -> Any:
    """A LocalCluster of `workers` one-thread processes with no dashboard. The scheduler opens an
    HTTP server even then (health routes), on port 8787 unless told otherwise, and warns when that
    port is taken (another sweep, a notebook's cluster): here it listens on a free local port."""
    from distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
    )


def _plan_on_dask(
    sweep: Sweep,
    todo: list[Any],
    journal: IO[str],
    key: str,
    rows: dict[int, dict[str, Any]],
    workers: int | None,
    scheduler: str | None,
    on_row: Callable[[int, int], None] | None,
    logs: Path | None = None,
) -> None:
    from distributed import Client, as_completed

    cluster = None
    if scheduler is None:
        cluster = local_cluster(workers or os.cpu_count() or 1)
    client = Client(scheduler if scheduler is not None else cluster)
    try:
        folder = None if logs is None else str(logs.resolve())
        # A bounded window of variants in flight, refilled as rows arrive: the first row comes at
        # once and Ctrl-C is heard between rows, however many variants there are (a million were
        # submitted up front before: no row in 150 s, SIGINT unheard).
        waiting = iter(todo)
        window = IN_FLIGHT * (workers or os.cpu_count() or 1)
        queue = as_completed(
            [
                client.submit(run_variant, str(sweep.base), v, folder, pure=False)
                for v in itertools.islice(waiting, window)
            ]
        )
        for future in queue:
            row = future.result()
            rows[row["id"]] = row
            append_row(journal, key, row)
            if on_row is not None:
                on_row(len(rows), len(sweep.variants))
            following = next(waiting, None)
            if following is not None:
                queue.add(client.submit(run_variant, str(sweep.base), following, folder, pure=False))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def write_table(table: list[dict[str, Any]], columns: tuple[str, ...], output: Path) -> None:
    """Rows as CSV or Parquet by the output's suffix, written whole or not at all."""
    with atomic_output(output) as stream:
        if output.suffix.lower() == ".csv":
            _csv(table, columns, stream)
        else:
            _parquet(table, columns, stream)


def _csv(table: list[dict[str, Any]], columns: tuple[str, ...], stream: BinaryIO) -> None:
    text = io.TextIOWrapper(stream, encoding="utf-8", newline="")
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(columns)
    for row in table:
        writer.writerow(
            ["" if row.get(c) is None else (repr(row[c]) if isinstance(row[c], float) else row[c]) for c in columns]
        )
    text.flush()
    text.detach()


def _parquet(table: list[dict[str, Any]], columns: tuple[str, ...], stream: BinaryIO) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({c: _typed([row.get(c) for row in table]) for c in columns}), stream)


def _typed(values: list[Any]) -> list[Any]:
    """A Parquet column has one type: a column whose cells mix them (an axis of values like
    [0.2, "big", true]) is written as text, each cell as the CSV writes it; None stays null."""
    kinds = {
        "bool" if isinstance(v, bool) else "number" if isinstance(v, int | float) else type(v).__name__
        for v in values
        if v is not None
    }
    if len(kinds) <= 1:
        return values
    return [None if v is None else repr(v) if isinstance(v, float) else str(v) for v in values]
