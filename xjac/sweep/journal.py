"""A sweep's journal (`OUTPUT.journal`): its rows as they arrive, bound to what they were planned from.

The first line names the binding: a SHA-256 of xjac's version, the sweep file's bytes, the base task's
bytes and the bytes of every URDF the base or a variant names. Each further line is one row with its
check, a SHA-256 of the binding and the row. A resumed sweep keeps a journaled row only when the
binding is this sweep's, the check holds, and the row is one this sweep would write for that variant:
its keys, its id, its parameters, and metrics of the right types. Anything else (a journal left by
an older base task, a row edited by hand, a torn last line) is planned again, and the sweep says how
many rows it did not trust. The journal is opened without following a link, and only as a regular
file (a FIFO would block the sweep).
"""

from __future__ import annotations

import errno
import fcntl
import functools
import hashlib
import io
import json
import math
import os
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from xjac.errors import OutputError
from xjac.sweep.rows import cell
from xjac.task.sweep import METRICS, Sweep, Variant, read_base
from xjac.version import __version__

HEADER = "xjac_sweep_journal"
VERSION = 1
STATUSES = ("completed", "stopped", "invalid", "error")
VERDICTS = ("ok", "violations", "stopped", None)
TEXT = ("status", "verdict", "violations", "hit_kinds", "error")
NUMBERS = ("first_hit_time", "min_clearance", "max_tracking_error", "max_joint_speed", "duration", "wall_time")


def journal_of(output: Path) -> Path:
    return output.with_name(output.name + ".journal")


PACKAGE = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=1)
def code_digest(package: Path = PACKAGE) -> str:
    """The hash of xjac's own source (every .py file of the package, by path and bytes): a journal
    from another build of the same version (its code changed) is not trusted."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(f"{path.relative_to(package)}\n".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def binding(sweep: Sweep) -> str:
    """What the rows depend on, hashed: xjac's version and code and every input file's bytes."""
    digest = hashlib.sha256(f"{HEADER} {VERSION} xjac {__version__} {code_digest()}\n".encode())
    files = [sweep.source, sweep.base, *urdf_files(sweep)]
    for path in files:
        try:
            data = path.read_bytes()
        except OSError:
            data = b"(unreadable)"
        digest.update(f"{path}\n{len(data)}\n".encode())
        digest.update(data)
    return digest.hexdigest()


def urdf_files(sweep: Sweep) -> list[Path]:
    """The URDF files the base task and the variants name (mechanism.urdf, relative to the base)."""
    names: set[str] = set()
    data = read_base(sweep.base).data
    mechanism = data.get("mechanism") if isinstance(data, dict) else None
    if isinstance(mechanism, dict) and isinstance(mechanism.get("urdf"), str):
        names.add(mechanism["urdf"])
    for variant in sweep.variants:
        for name, value in variant.params:
            if name == "mechanism.urdf" and isinstance(value, str):
                names.add(value)
    return [(sweep.base.parent / name).resolve() for name in sorted(names)]


def _check(key: str, row: dict[str, Any]) -> str:
    return hashlib.sha256((key + json.dumps(row, sort_keys=True, allow_nan=False)).encode()).hexdigest()


@dataclass
class Resumed:
    """The rows a journal holds that this sweep trusts, and how many lines it did not."""

    rows: dict[int, dict[str, Any]]
    distrusted: int  # row lines not kept
    bound: bool  # the journal's header is this sweep's binding (else it is started over)
    stale: bool  # there was a journal, for other inputs (or in another format): no row kept


@contextmanager
def opened(path: Path, sweep: Sweep, key: str, with_logs: bool) -> Iterator[tuple[Resumed, IO[str]]]:
    """The journal, locked for this sweep alone (a second sweep writing the same output is refused:
    two had mixed their rows), read (see the module docstring) and ready to append rows to; started
    over with this sweep's header unless it already has it."""
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK
    try:
        descriptor = os.open(path, flags, 0o666)
    except OSError as error:
        raise _refused(path, error) from None
    with os.fdopen(descriptor, "r+b", buffering=0) as raw:
        if not stat.S_ISREG(os.fstat(raw.fileno()).st_mode):
            raise OutputError(f"{path}: the sweep's journal is not a regular file (a FIFO or device is never used)")
        try:
            fcntl.flock(raw.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(
                f"{path}: another sweep is writing this output now (its journal is locked); wait for it or choose another -o"
            ) from None
        resumed = _resumed(raw.read().decode("utf-8", errors="replace").splitlines(), sweep, key, with_logs)
        if not resumed.bound:
            raw.seek(0)
            raw.truncate()
            raw.write((json.dumps({HEADER: VERSION, "binding": key}) + "\n").encode())
        else:
            raw.seek(0, os.SEEK_END)
        stream = io.TextIOWrapper(raw, encoding="utf-8", write_through=True)
        try:
            yield resumed, stream
        finally:
            stream.detach()


def _resumed(lines: list[str], sweep: Sweep, key: str, with_logs: bool) -> Resumed:
    if not lines:
        return Resumed({}, 0, False, False)
    header = _json(lines[0])
    if not (isinstance(header, dict) and header.get(HEADER) == VERSION and header.get("binding") == key):
        return Resumed({}, len(lines) - 1, False, True)
    rows: dict[int, dict[str, Any]] = {}
    distrusted = 0
    for line in lines[1:]:
        record = _json(line)
        row = record.get("row") if isinstance(record, dict) else None
        if (
            isinstance(row, dict)
            and record.get("check") == _check(key, row)
            and isinstance(row.get("id"), int)
            and not isinstance(row.get("id"), bool)
            and 0 <= row["id"] < len(sweep.variants)
            and valid_row(row, sweep, sweep.variants[row["id"]], with_logs)
        ):
            rows[row["id"]] = row
        else:
            distrusted += 1
    return Resumed(rows, distrusted, True, False)


def _json(line: str) -> Any:
    try:
        return json.loads(line, parse_constant=_refuse)
    except (ValueError, RecursionError):
        return None


def _refuse(name: str) -> Any:
    raise ValueError(name)


def valid_row(row: dict[str, Any], sweep: Sweep, variant: Variant, with_logs: bool) -> bool:
    """Whether `row` is one run_variant could have written for `variant` of this sweep."""
    expected = {"id", *sweep.fields, *METRICS}
    if set(row) - {"log"} != expected or (with_logs and row.get("status") not in ("invalid", "error")) != (
        "log" in row
    ):
        return False
    if row["id"] != variant.id or any(row.get(name) != cell(value) for name, value in variant.params):
        return False
    if row["status"] not in STATUSES or row["verdict"] not in VERDICTS:
        return False
    if any(row[name] is not None and not isinstance(row[name], str) for name in TEXT):
        return False
    if not (isinstance(row["exit_code"], int) and row["exit_code"] in (0, 1, 3, 4)):
        return False
    if row["hits"] is not None and not (isinstance(row["hits"], int) and not isinstance(row["hits"], bool)):
        return False
    if row["collision"] is not None and not isinstance(row["collision"], bool):
        return False
    for name in NUMBERS:
        value = row[name]
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value)
        ):
            return False
    return "log" not in row or isinstance(row["log"], str)


def _refused(path: Path, error: OSError) -> OutputError:
    if error.errno == errno.ELOOP:
        return OutputError(f"{path}: the sweep's journal is a symbolic link (never followed: remove it)")
    if error.errno == errno.ENXIO:
        return OutputError(f"{path}: the sweep's journal is not a regular file (a FIFO or device is never used)")
    return OutputError(f"{path}: the sweep's journal cannot be opened ({error.strerror})")


def append_row(stream: IO[str], key: str, row: dict[str, Any]) -> None:
    stream.write(json.dumps({"row": row, "check": _check(key, row)}, allow_nan=False) + "\n")
    stream.flush()
