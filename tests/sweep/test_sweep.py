"""`xjac sweep`: the same table on any number of Dask workers, resumable, bad input marked, bad variants rows."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS
from xjac.errors import InputError
from xjac.sweep.engine import journal_of, run_sweep
from xjac.task.sweep import field_location, load_sweep

pytest.importorskip("distributed")
XJAC = shutil.which("xjac")


def _sweep(tmp_path: Path, axes: str, name: str = "small") -> Path:
    path = tmp_path / f"{name}.yaml"
    shutil.copy(TASKS / "avoid_class4.yaml", tmp_path / "avoid_class4.yaml")
    path.write_text(f"name: {name}\nbase: avoid_class4.yaml\naxes:\n{axes}")
    return path


AXES = """  - {field: "obstacles[0].center[0]", grid: {start: 2.1, stop: 2.5, num: 3}}
  - {field: redundancy.method, values: [extended_jacobian, pseudoinverse]}
"""


def _without_wall_time(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "wall_time"} for row in rows]


def test_two_workers_give_the_table_one_worker_gives(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep(tmp_path, AXES))
    one = run_sweep(sweep, tmp_path / "one.csv", workers=1)
    two = run_sweep(sweep, tmp_path / "two.csv", workers=2)
    assert len(one) == 6 and _without_wall_time(one) == _without_wall_time(two)
    assert [row["id"] for row in one] == list(range(6))
    with open(tmp_path / "two.csv", newline="") as handle:
        table = list(csv.DictReader(handle))
    assert [row["redundancy.method"] for row in table] == ["extended_jacobian", "pseudoinverse"] * 3
    assert {row["exit_code"] for row in table} <= {"0", "3"}
    assert not journal_of(tmp_path / "two.csv").exists()


class Interrupted(Exception):
    pass


def _interrupted(sweep: Any, output: Path, after: int) -> None:
    """A real interruption: the sweep's progress callback raises after `after` rows."""

    def stop(done: int, total: int) -> None:
        if done >= after:
            raise Interrupted

    with pytest.raises(Interrupted):
        run_sweep(sweep, output, workers=1, on_row=stop)
    assert journal_of(output).is_file() and not output.exists()


def _lines(output: Path) -> list[dict]:
    return [json.loads(line) for line in journal_of(output).read_text().splitlines()]


def test_an_interrupted_sweep_resumes_to_the_same_table(tmp_path: Path) -> None:
    sweep = load_sweep(_sweep(tmp_path, AXES))
    whole = _whole(sweep, tmp_path)
    output = tmp_path / "resumed.csv"
    _interrupted(sweep, output, 3)
    header, *records = _lines(output)
    assert header["xjac_sweep_journal"] == 1 and len(records) >= 3
    kept = {r["row"]["id"]: r["row"]["wall_time"] for r in records[:-1]}
    journal = journal_of(output)
    journal.write_bytes(journal.read_bytes()[:-20])  # the last line torn mid-write
    notes: list[str] = []
    resumed = run_sweep(sweep, output, workers=1, notes=notes)
    assert _without_wall_time(resumed) == _without_wall_time(whole)
    assert {k: resumed[k]["wall_time"] for k in kept} == kept  # not replanned
    assert notes == [f"{journal}: 1 row(s) damaged or not this sweep's: planned again"]
    assert not journal.exists()


def test_a_journal_left_by_another_base_task_is_not_trusted(tmp_path: Path) -> None:
    """The base task changed after the interruption (the obstacle shrank): every row is planned
    again (before, the journal's old collision results were taken verbatim, exit 0)."""
    path = _sweep(tmp_path, AXES)
    output = tmp_path / "stale.csv"
    _interrupted(load_sweep(path), output, 4)
    base = tmp_path / "avoid_class4.yaml"
    base.write_text(base.read_text().replace("radius: 0.2", "radius: 0.1", 1))
    assert "radius: 0.1" in base.read_text()
    sweep = load_sweep(path)
    notes: list[str] = []
    resumed = run_sweep(sweep, output, workers=1, notes=notes)
    fresh = run_sweep(sweep, tmp_path / "fresh.csv", workers=1)
    assert _without_wall_time(resumed) == _without_wall_time(fresh)
    assert len(notes) == 1 and "not bound to these inputs" in notes[0]


def _recheck(record: dict, key: str) -> dict:
    from xjac.sweep.journal import _check

    return {"row": record["row"], "check": _check(key, record["row"])}


@pytest.mark.parametrize(
    ("forgery", "recheck"),
    [
        (lambda row: row.update(min_clearance=9.0), False),  # edited by hand: its check fails
        (lambda row: row.update(hits="many"), True),  # the check recomputed: a wrong type
        (lambda row: row.update(collision=1), True),
        (lambda row: row.update(id=99), True),
        (lambda row: row.update({"obstacles[0].center[0]": 7.0}), True),  # another variant's parameters
        (lambda row: row.pop("verdict"), True),
        (lambda row: row.update(first_hit_time=[1.0]), True),
    ],
)
def test_a_forged_row_is_planned_again(tmp_path: Path, forgery: Any, recheck: bool) -> None:
    """A journal of this sweep's real rows (header and checks as run_sweep writes them, the first row
    forged): the forged row is planned again and the table is the fresh one."""
    from xjac.sweep.journal import HEADER, _check, binding

    sweep = load_sweep(_sweep(tmp_path, AXES))
    whole = _whole(sweep, tmp_path)
    key = binding(sweep)
    records = [{HEADER: 1, "binding": key}] + [{"row": dict(row), "check": _check(key, row)} for row in whole[:3]]
    forgery(records[1]["row"])
    if recheck:
        records[1] = _recheck(records[1], key)
    output = tmp_path / "forged.csv"
    journal_of(output).write_text("".join(json.dumps(r) + "\n" for r in records))
    notes: list[str] = []
    resumed = run_sweep(sweep, output, workers=1, notes=notes)
    assert _without_wall_time(resumed) == _without_wall_time(whole)
    assert [resumed[k]["wall_time"] for k in (1, 2)] == [whole[k]["wall_time"] for k in (1, 2)]  # kept
    assert notes == [f"{journal_of(output)}: 1 row(s) damaged or not this sweep's: planned again"]


def _whole(sweep: Any, tmp_path: Path) -> list[dict]:
    """The fresh table of AXES over avoid_class4, planned once per test process (rows hold no paths)."""
    if not _WHOLE:
        _WHOLE.extend(run_sweep(sweep, tmp_path / "whole.csv", workers=1))
    return _WHOLE


def test_a_journal_that_is_a_link_or_a_fifo_or_locked_is_refused(tmp_path: Path) -> None:
    import fcntl
    import os

    from xjac.errors import OutputError

    sweep = load_sweep(_sweep(tmp_path, AXES))
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    journal_of(tmp_path / "link.csv").symlink_to(target)
    with pytest.raises(OutputError, match="symbolic link"):
        run_sweep(sweep, tmp_path / "link.csv", workers=1)
    assert target.read_text() == "keep me"
    os.mkfifo(journal_of(tmp_path / "fifo.csv"))
    with pytest.raises(OutputError, match="not a regular file"):
        run_sweep(sweep, tmp_path / "fifo.csv", workers=1)
    held = journal_of(tmp_path / "busy.csv")
    with open(held, "w") as other:
        fcntl.flock(other.fileno(), fcntl.LOCK_EX)
        with pytest.raises(OutputError, match="another sweep is writing this output"):
            run_sweep(sweep, tmp_path / "busy.csv", workers=1)
    assert not (tmp_path / "busy.csv").exists()


def test_a_variant_whose_task_is_invalid_is_a_row(tmp_path: Path) -> None:
    axes = '  - {field: "obstacles[0].radius", values: [0.2, -1.0]}\n'
    rows = run_sweep(load_sweep(_sweep(tmp_path, axes)), tmp_path / "bad.csv", workers=1)
    assert rows[0]["exit_code"] in (0, 3) and rows[1]["exit_code"] == 4
    assert rows[1]["status"] == "invalid" and "obstacles.0.radius" in rows[1]["error"]


def test_a_bad_axis_path_is_one_marked_line(tmp_path: Path) -> None:
    path = _sweep(
        tmp_path, '  - {field: "obstacles[3].center", values: [[1, 1]]}\n  - {field: "path..x", values: [1]}\n'
    )
    with pytest.raises(InputError) as caught:
        load_sweep(path)
    lines = caught.value.lines()
    assert len(lines) == 2 and lines[0].startswith(f"{path}:4:") and "names no field" in lines[0]
    assert "is not a field path" in lines[1]
    assert XJAC
    done = subprocess.run([XJAC, "sweep", str(path), "-o", str(tmp_path / "x.csv")], capture_output=True, text=True)
    assert done.returncode == 4 and done.stderr.strip().splitlines() == lines and not (tmp_path / "x.csv").exists()


def test_an_axis_may_not_overwrite_a_column_or_another_axis(tmp_path: Path) -> None:
    """Regression: an axis on `id` ended in a traceback (KeyError: its values replaced the rows'
    ids); two axes on one field silently kept the second's values. Both are one marked line each."""
    path = _sweep(
        tmp_path,
        "  - {field: id, values: [1, 2]}\n"
        '  - {field: "obstacles[0].radius", values: [0.1]}\n'
        '  - {field: "obstacles[0].radius", values: [0.2]}\n',
    )
    with pytest.raises(InputError) as caught:
        load_sweep(path)
    lines = caught.value.lines()
    assert len(lines) == 2
    assert "'id' is a column of the sweep's table" in lines[0]
    assert "swept twice (also at axes.1)" in lines[1] and lines[1].startswith(f"{path}:")
    assert XJAC
    done = subprocess.run([XJAC, "sweep", str(path), "-o", str(tmp_path / "x.csv")], capture_output=True, text=True)
    assert done.returncode == 4 and "Traceback" not in done.stderr and not (tmp_path / "x.csv").exists()


def _random_sweep(tmp_path: Path, random: str) -> Path:
    path = tmp_path / "random.yaml"
    shutil.copy(TASKS / "avoid_class4.yaml", tmp_path / "avoid_class4.yaml")
    path.write_text(f"name: random\nbase: avoid_class4.yaml\nrandom: {random}\n")
    return path


@pytest.mark.parametrize(
    ("sweep", "problem"),
    [  # each ran: 1e10 variants built before the size check (MemoryError after 71 s), two tracebacks
        (
            '  - {field: "obstacles[0].center[0]", grid: {start: 2.0, stop: 2.6, num: 100000}}\n'
            '  - {field: "obstacles[0].center[1]", grid: {start: -0.3, stop: 0.3, num: 100000}}\n',
            "axes: 10000000000 variants (the product of the axes' sizes); at most 1000000",
        ),
        ('{n: 3, seed: -5, ranges: {"obstacles[0].center[0]": [2.0, 2.6]}}', "random.seed: must be >= 0 (got -5)"),
        (
            '{n: 3, ranges: {"obstacles[0].center[0]": [2.6, 2.0]}}',
            "random: the range of 'obstacles[0].center[0]' is [2.6, 2]: give it low first",
        ),
    ],
)
def test_a_sweep_too_large_or_malformed_is_refused_at_once(tmp_path: Path, sweep: str, problem: str) -> None:
    import time

    path = _sweep(tmp_path, sweep) if sweep.startswith("  -") else _random_sweep(tmp_path, sweep)
    assert XJAC
    started = time.monotonic()
    done = subprocess.run([XJAC, "sweep", str(path), "-o", str(tmp_path / "x.csv")], capture_output=True, text=True)
    assert time.monotonic() - started < 20
    [line] = done.stderr.strip().splitlines()
    assert done.returncode == 4 and line.startswith(f"{path}:") and line.endswith(problem), line
    assert not (tmp_path / "x.csv").exists()


def test_the_console_script_runs_the_example_sweep(tmp_path: Path) -> None:
    assert XJAC
    out = tmp_path / "example.parquet"
    done = subprocess.run(
        [XJAC, "sweep", str(TASKS / "sweeps" / "class4_position.yaml"), "-o", str(out), "--workers", "2", "--json"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["variants"] == 98
    import pyarrow.parquet as pq

    table = pq.read_table(out).to_pydict()
    assert len(table["id"]) == 98 and set(table["redundancy.method"]) == {"extended_jacobian", "pseudoinverse"}
    # the summary counts the variants that stopped or have violations too (it said "0 invalid or failed")
    flagged = sum(1 for code in table["exit_code"] if code == 3)
    assert flagged > 0 and summary["stopped_or_violations"] == flagged and summary["failed"] == 0
    assert summary["ok"] == 98 - flagged
    assert f"98 variants: {98 - flagged} ok, {flagged} stopped or with violations" in done.stderr


@pytest.mark.parametrize("column", ["verdict", "status", "hit_kinds", "error", "violations", "nothing"])
def test_a_text_column_to_map_is_refused_before_the_sweep_runs(tmp_path: Path, column: str) -> None:
    """Regression: --plot --column verdict ended in a traceback after every variant was planned."""
    import time

    path = _sweep(tmp_path, AXES)
    assert XJAC
    started = time.monotonic()
    command = [XJAC, "sweep", str(path), "-o", str(tmp_path / "x.csv"), "--plot", str(tmp_path / "x.png")]
    done = subprocess.run([*command, "--column", column], capture_output=True, text=True)
    assert time.monotonic() - started < 20
    [line] = done.stderr.strip().splitlines()
    assert done.returncode == 4 and line.startswith(f"(command line):1:1: --column: {column!r} is not a numeric column")
    assert not (tmp_path / "x.csv").exists() and not (tmp_path / "x.png").exists()


names = st.from_regex(r"[a-z_][a-z0-9_]{0,6}", fullmatch=True)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(names, st.lists(st.integers(0, 99), max_size=2)), min_size=1, max_size=4))
def test_field_paths_parse_to_their_keys_and_indexes(parts: list[tuple[str, list[int]]]) -> None:
    text = ".".join(name + "".join(f"[{i}]" for i in indexes) for name, indexes in parts)
    expected: list[str | int] = []
    for name, indexes in parts:
        expected += [name, *indexes]
    assert field_location(text) == tuple(expected)


@pytest.mark.parametrize("text", ["", "a.", ".a", "a[", "a[x]", "a..b", "a[-1]", "1a", "a b"])
def test_malformed_field_paths_are_refused(text: str) -> None:
    with pytest.raises(ValueError):
        field_location(text)


def test_logs_of_every_variant_read_back_with_the_rows_verdict(tmp_path: Path) -> None:
    from xjac.recording.reader import read_log
    from xjac.reporting.analysis import analyze

    sweep = load_sweep(_sweep(tmp_path, AXES))
    rows = run_sweep(sweep, tmp_path / "with_logs.csv", workers=1, logs=tmp_path / "logs")
    for row in rows:
        report = analyze(read_log(Path(row["log"]))).report
        assert report["verdict"] == row["verdict"] and report["method"] == row["redundancy.method"]
        assert abs(report["max_tracking_error"] - row["max_tracking_error"]) < 1e-12
    with open(tmp_path / "with_logs.csv", newline="") as handle:
        assert "log" in next(csv.reader(handle))


FIELDS = ["obstacles[0].center[0]", "obstacles[0].radius", "settings.rate", "id", "path..x", "nothing.here"]


@settings(max_examples=150, deadline=None)
@given(
    st.one_of(
        st.lists(
            st.tuples(st.sampled_from(FIELDS), st.integers(-2, 3_000_000), st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
            min_size=1,
            max_size=3,
        ),
        st.tuples(st.integers(-5, 2_000_000), st.integers(-(2**64), 2**64), st.floats(-10, 10), st.floats(-10, 10)),
    )
)
def test_random_sweep_files_load_or_are_refused_in_marked_lines(tmp_path_factory, drawn) -> None:  # noqa: ANN001
    """Random axes (sizes to 3e6 each, fields good and bad) and random `random:` blocks (seeds and
    counts out of range, reversed ranges): load_sweep returns a sweep of at most MAX_VARIANTS
    variants, or refuses with lines marked FILE:LINE:COL; a file over the limit is refused before
    anything is built (its peak memory is held to 16 MB: 1e10 variants once ran out of memory). No
    time is asserted: under load a legal 475,680-variant file took 15 s to build."""
    import math
    import tracemalloc

    from xjac.task.sweep import MAX_VARIANTS

    tmp_path = tmp_path_factory.mktemp("sweep")
    if isinstance(drawn, list):
        axes = "".join(
            f'  - {{field: "{field}", grid: {{start: {a!r}, stop: {b!r}, num: {num}}}}}\n' for field, num, a, b in drawn
        )
        path = _sweep(tmp_path, axes)
    else:
        n, seed, a, b = drawn
        path = _random_sweep(
            tmp_path, f'{{n: {n}, seed: {seed}, ranges: {{"obstacles[0].center[0]": [{a!r}, {b!r}]}}}}'
        )
    count = math.prod(max(num, 0) for _, num, _, _ in drawn) if isinstance(drawn, list) else drawn[0]
    over = count > MAX_VARIANTS
    if over:
        tracemalloc.start()
    try:
        sweep = load_sweep(path)
    except InputError as error:
        assert error.lines() and all(line.startswith(f"{path}:") for line in error.lines()), error.lines()
    else:
        assert not over and 1 <= len(sweep.variants) <= MAX_VARIANTS
    finally:
        if over:
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
    if over:
        assert peak < 16e6, peak  # nothing built before the count was checked


def test_grid_values_are_the_numbers_a_user_wrote() -> None:
    """Regression: linspace gave -0.19999999999999998 where the grid means -0.2 (and the table said so)."""
    sweep = load_sweep(TASKS / "sweeps" / "class4_position.yaml")
    values = {dict(v.params)["obstacles[0].center[1]"] for v in sweep.variants}
    assert values == {-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3}
    assert {dict(v.params)["obstacles[0].center[0]"] for v in sweep.variants} == {2.0, 2.1, 2.2, 2.3, 2.4, 2.5, 2.6}


def test_a_cluster_starts_while_port_8787_is_taken() -> None:
    """Under xdist two sweeps started clusters at once: with dashboard_address=None the scheduler
    still opened its HTTP server on 8787 and warned that the port was in use, which with warnings as
    errors failed the cluster. Here 8787 is held (by this test, or already by someone else)."""
    import socket
    import warnings

    from distributed import Client

    from xjac.sweep.engine import local_cluster

    held = socket.socket()
    try:
        try:
            held.bind(("127.0.0.1", 8787))
            held.listen(1)
        except OSError:
            pass  # already taken: the case under test all the same
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            cluster = local_cluster(1)
            try:
                with Client(cluster) as client:
                    assert client.submit(sum, [1, 2], pure=False).result() == 3
                    assert cluster.scheduler.http_server.port != 8787
            finally:
                cluster.close()
    finally:
        held.close()


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner, max_size=3),
    max_leaves=6,
)


_WHOLE: list[dict] = []


def _plausible(field: str, value: Any) -> bool:
    """Whether a value has the type a row's field takes (an extra field `x` never has)."""
    number = isinstance(value, int | float) and not isinstance(value, bool)
    return {
        "id": isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 6,
        "status": value in ("completed", "stopped", "invalid", "error"),
        "exit_code": value in (0, 1, 3, 4) and not isinstance(value, bool),
        "hits": isinstance(value, int) and not isinstance(value, bool),
        "min_clearance": value is None or number,
        "collision": value is None or isinstance(value, bool),
        "error": isinstance(value, str),
    }.get(field, False)


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 5),
            st.sampled_from(["keep", "value", "value_rechecked", "garbage", "drop_key"]),
            st.sampled_from(["id", "status", "exit_code", "hits", "min_clearance", "collision", "error", "x"]),
            JSON_VALUES,
            st.binary(max_size=30),
        ),
        max_size=8,
    )
)
def test_random_journals_resume_to_the_fresh_table(lines: list) -> None:
    """Random journals made of real rows, rows with a field replaced (with and without a recomputed
    check), dropped keys and garbage bytes: the resumed table is always the one a fresh run writes."""
    import tempfile

    from xjac.sweep.journal import HEADER, _check, binding

    for (
        _,
        how,
        field,
        value,
        _,
    ) in lines:  # a rechecked edit of the right type is a consistent forgery, trusted by design
        assume(how != "value_rechecked" or not _plausible(field, value))
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        sweep = load_sweep(_sweep(tmp, AXES))
        whole = _whole(sweep, tmp)
        key = binding(sweep)
        out = [json.dumps({HEADER: 1, "binding": key}).encode()]
        for k, how, field, value, garbage in lines:
            row = dict(whole[k])
            if how == "garbage":
                out.append(garbage.replace(b"\n", b" "))
                continue
            if how.startswith("value"):
                row[field] = value
            elif how == "drop_key":
                row.pop(field, None)
            check = _check(key, row) if how in ("keep", "value_rechecked", "drop_key") else "0" * 64
            out.append(json.dumps({"row": row, "check": check}).encode())
        output = tmp / "resumed.csv"
        journal_of(output).write_bytes(b"\n".join(out) + b"\n")
        resumed = run_sweep(sweep, output, workers=1)
        assert _without_wall_time(resumed) == _without_wall_time(whole)


def test_an_axis_of_mixed_types_writes_parquet_as_text(tmp_path: Path) -> None:
    """values: [0.2, "big", [1, 2], true] made pyarrow refuse the column (a traceback after the
    whole sweep ran); such a column is text, each cell as the CSV has it. true is no radius."""
    import pyarrow.parquet as pq

    axes = '  - {field: "obstacles[0].radius", values: [0.2, "big", [1, 2], true]}\n'
    sweep = load_sweep(_sweep(tmp_path, axes))
    rows = run_sweep(sweep, tmp_path / "mixed.parquet", workers=1)
    table = pq.read_table(tmp_path / "mixed.parquet")
    assert table.column("obstacles[0].radius").to_pylist() == ["0.2", "big", "[1, 2]", "True"]
    assert table.column("exit_code").to_pylist() == [row["exit_code"] for row in rows]
    assert [row["exit_code"] for row in rows][1:] == [4, 4, 4]
    assert "not true or false" in rows[3]["error"]


def test_a_sweep_over_a_urdf_task_gives_the_rows_single_plans_give(tmp_path: Path) -> None:
    """Issue 34: the shipped Panda sweep (a URDF task, two methods at two rates) plans every row,
    each row is what `xjac plan` gives on that variant written as a task file, and every
    variant's log reads back (its URDF attached) to the row's verdict."""
    import yaml

    from xjac.recording.reader import read_log
    from xjac.reporting.analysis import analyze
    from xjac.resolve.planner import plan
    from xjac.task.entry import load_task

    sweep = load_sweep(TASKS / "sweeps" / "panda_line_methods.yaml")
    rows = run_sweep(sweep, tmp_path / "panda.csv", workers=1, logs=tmp_path / "logs")
    assert [row["status"] for row in rows] == ["completed"] * 4
    base = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    base["mechanism"]["urdf"] = str(TASKS / "robots" / "panda.urdf")
    for row in rows:
        variant = {**base, "redundancy": {**base["redundancy"], "method": row["redundancy.method"]}}
        variant["settings"] = {**base.get("settings", {}), "rate": row["settings.rate"]}
        path = tmp_path / f"variant{row['id']}.yaml"
        path.write_text(yaml.safe_dump(variant))
        run = plan(load_task(path).problem)
        assert run.status == "completed" and not run.violations and row["verdict"] == "ok"
        assert run.samples == int(round(2.5 * row["settings.rate"])) + 1
        assert abs(float(run.tracking_error.max()) - row["max_tracking_error"]) < 1e-15
        report = analyze(read_log(Path(row["log"]))).report
        assert report["verdict"] == row["verdict"] and report["method"] == row["redundancy.method"]
        assert abs(report["max_tracking_error"] - row["max_tracking_error"]) < 1e-15


@pytest.mark.slow
def test_a_million_variant_sweep_gives_rows_at_once_and_hears_ctrl_c(tmp_path: Path) -> None:
    """`random: {n: 1000000}` gave no row in 150 s and ignored SIGINT (a million futures were
    submitted before the first row): a bounded window is in flight, rows are journaled as they come,
    and Ctrl-C ends the sweep with exit 130, its journal kept for a resume."""
    import signal
    import subprocess
    import time

    from tests.conftest import SCRIPT

    shutil.copy(TASKS / "ex3_2_class4_obstacle.yaml", tmp_path / "base.yaml")
    sweep = tmp_path / "million.yaml"
    sweep.write_text("base: base.yaml\nrandom:\n  n: 1000000\n  ranges:\n    settings.rate: [20, 40]\n")
    output = tmp_path / "million.csv"
    journal = journal_of(output)
    started = time.monotonic()
    run = subprocess.Popen(
        [SCRIPT, "sweep", str(sweep), "-o", str(output), "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        while time.monotonic() - started < 240:
            if journal.is_file() and len(journal.read_text().splitlines()) >= 3:  # the header and two rows
                break
            assert run.poll() is None, "the sweep ended before its first rows"
            time.sleep(0.5)
        else:
            pytest.fail("no row of the million-variant sweep in 240 s")
        run.send_signal(signal.SIGINT)
        code = run.wait(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert code == 130
    assert journal.is_file() and not output.exists()
