"""A log's samples as a table: CSV, NumPy .npz or Parquet, one row per sample, from the log alone.

Columns (documented in the README): time [s]; joint1..jointn [rad]; joint1_velocity.. [rad/s];
joint1_acceleration.. [rad/s^2] when the log has them (a run timed under limits); tip_x, tip_y,
target_x, target_y (and tip_z, target_z of a spatial tip, with tip_rx.. target_rz, the rotation
vector of a pose; or tip_orientation, target_orientation of a planar task with an orientation); tracking_error; residual (|G| of the active constraint); sigma_min_J,
sigma_min_Je (units-free, as the planner reports them); det_Je; constraint (the active constraint's
name). Floats are written by repr in CSV, so a reader gets back exactly the logged values.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import replace
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from xjac.arrays import FloatArray
from xjac.atomic import atomic_output
from xjac.errors import InputError, LogError
from xjac.kinematics.model import ChainModel, joint_name, joint_names
from xjac.recording.reader import RecordedLog
from xjac.recording.recorded import RecordedRun, finite_vector, recorded_run, same_time
from xjac.reporting.analysis import CHUNK, problem_from_log
from xjac.version import __version__

FORMATS = (".csv", ".npz", ".parquet")
STATE_COLUMNS = ("tracking_error", "constraint_residual", "sigma_min_J", "sigma_min_Je", "det_Je")


#: Columns other than the joints' (a joint named like one of them keeps the joint1.. names)
OTHER_COLUMNS = frozenset(
    {"time", "constraint", "residual", *STATE_COLUMNS}
    | {
        f"{side}_{axis}"
        for side in ("tip", "target")
        for axis in ("x", "y", "z", "rx", "ry", "rz", "dx", "dy", "dz", "orientation")
    }
)


def _joint_columns(chain: ChainModel) -> list[str]:
    """The joints' column names: a URDF's joint names, or joint1..jointn (a planar chain, or where a
    name would collide with another column)."""
    n = chain.n
    given = [joint_name(chain, k + 1) for k in range(n)]
    columns = [*given, *(f"{g}_velocity" for g in given), *(f"{g}_acceleration" for g in given)]
    if all(given) and len(set(columns)) == len(columns) and not set(columns) & OTHER_COLUMNS:
        return given
    return [f"joint{k + 1}" for k in range(n)]


def columns(log: RecordedLog) -> dict[str, FloatArray | np.ndarray]:
    """Every column of the table, in order (numbers as float arrays, the constraint as strings)."""
    chain = problem_from_log(log).chain
    n, m = chain.n, chain.m
    run, tips, state = _with_valid_states(log, recorded_run(log, n, m, joint_names(chain)), m)
    out: dict[str, FloatArray | np.ndarray] = {"time": run.t}
    names = _joint_columns(chain)
    for k in range(n):
        out[names[k]] = run.theta[:, k]
    for k in range(n):
        out[f"{names[k]}_velocity"] = run.theta_dot[:, k]
    if run.theta_ddot is not None:
        for k in range(n):
            out[f"{names[k]}_acceleration"] = run.theta_ddot[:, k]
    tips = _checked_tips(log, chain, run.t, run.theta, tips)
    # grouped by quantity: the tip's position, then its reference's, then orientations or directions
    axes = "xyz" if chain.dimension == 3 else "xy"
    for side, values in (("tip", tips), ("target", run.target)):
        for k, axis in enumerate(axes):
            out[f"{side}_{axis}"] = values[:, k]
    if chain.dimension == 3 and m == 6:  # a pose's rotation vector [rad]
        for side, values in (("tip", tips), ("target", run.target)):
            for k, axis in enumerate("xyz"):
                out[f"{side}_r{axis}"] = values[:, 3 + k]
    elif chain.dimension == 3 and m == 5:  # a tool axis's world direction (unit vector), from its chart
        for side, values in (("tip", tips), ("target", run.target)):
            direction = chain.direction(values)  # type: ignore[attr-defined]
            for k, axis in enumerate("xyz"):
                out[f"{side}_d{axis}"] = direction[:, k]
    elif chain.dimension == 2 and m == 3:  # the planar task's orientation [rad]
        out["tip_orientation"], out["target_orientation"] = tips[:, 2], run.target[:, 2]
    for j, key in enumerate(STATE_COLUMNS):
        out["residual" if key == "constraint_residual" else key] = state[:, j]
    recomputed = chain.task_error(tips, run.target)  # the tracking error of the tips the table carries
    off = np.abs(recomputed - out["tracking_error"]) > CONSISTENT * chain.reach
    if np.any(off):
        log.losses.append(
            f"/xjac/state: the logged tracking error contradicts the tip and target at {int(np.sum(off))} samples; "
            "the table carries the recomputed one"
        )
        out["tracking_error"] = np.where(off, recomputed, out["tracking_error"])
    out["constraint"] = np.array(run.constraint, dtype=str)
    return out


def _with_valid_states(log: RecordedLog, run: RecordedRun, m: int) -> tuple[RecordedRun, FloatArray, FloatArray]:
    """The samples whose state message has a valid tip and every state column, with those tips
    (k, m) and columns (k, len(STATE_COLUMNS)), each message decoded once; the others are a loss
    (one damaged value cost the whole table before; analyze skips such samples alike)."""
    messages = log.messages.get("/xjac/state")
    index = same_time(log.time_array("/xjac/state"), run.ns)  # every sample has one (recorded_run())
    tips, state = np.empty((len(run.ns), m)), np.empty((len(run.ns), len(STATE_COLUMNS)))
    keep = np.zeros(len(run.ns), dtype=bool)
    for row, k in enumerate(index.tolist()):
        message = messages[k] if messages is not None else {}
        tip = finite_vector(message.get("tip"), m)
        values = finite_vector([message.get(key) for key in STATE_COLUMNS], len(STATE_COLUMNS))
        if tip is not None and values is not None:
            keep[row], tips[row], state[row] = True, tip, values
    if not np.any(keep):
        raise LogError(f"{log.path}: no state message has a valid tip and state values; nothing exported")
    if np.all(keep):
        return run, tips, state
    log.losses.append(
        f"/xjac/state: {int(np.sum(~keep))} sample(s) with a missing or invalid tip or state value; skipped"
    )
    kept = replace(
        run,
        t=run.t[keep],
        theta=run.theta[keep],
        theta_dot=run.theta_dot[keep],
        target=run.target[keep],
        constraint=[name for name, kept in zip(run.constraint, keep, strict=True) if kept],
        theta_ddot=None if run.theta_ddot is None else run.theta_ddot[keep],
        ns=run.ns[keep],
    )
    return kept, tips[keep], state[keep]


#: relative to the reach: a logged tip farther than this from the joints' own tip contradicts them
CONSISTENT = 1e-9


def _checked_tips(
    log: RecordedLog, chain: ChainModel, t: FloatArray, theta: FloatArray, tips: FloatArray
) -> FloatArray:
    """The logged tips where they agree with the logged joints (to CONSISTENT x the reach, so an
    honest log exports exactly what it holds); where they contradict them (a forged or damaged log),
    a loss says so and the table carries the tips the joints give."""
    fresh = np.empty(tips.shape)
    for begin in range(0, len(theta), CHUNK):  # the chain's frames of CHUNK samples at a time
        fresh[begin : begin + CHUNK] = chain.task_value(theta[begin : begin + CHUNK])
    if chain.angular_task:  # a planar orientation: the angle nearest the logged one (whole turns apart)
        fresh = tips + chain.task_difference(fresh, tips)
    gap = chain.task_error(tips, fresh)
    worst = int(np.argmax(gap)) if gap.size else 0
    if gap.size and gap[worst] > CONSISTENT * chain.reach:
        log.losses.append(
            f"/xjac/state: the logged tip contradicts the logged joints by {gap[worst]:.3g} at t = {t[worst]:.6f} s "
            f"({int(np.sum(gap > CONSISTENT * chain.reach))} samples); the table carries the tip of the joints"
        )
    bad = gap > CONSISTENT * chain.reach
    return np.where(bad[:, None], fresh, tips)


def units(table: dict[str, Any], joints: list[str], prismatic: list[bool]) -> dict[str, str]:
    """Each column's unit (the parquet file's schema metadata, docs/log.md's table)."""
    out = {"time": "s", "constraint": ""}
    for name, slides in zip(joints, prismatic, strict=True):
        base = "length" if slides else "rad"
        out[name], out[f"{name}_velocity"], out[f"{name}_acceleration"] = base, f"{base}/s", f"{base}/s^2"
    for column in table:
        if column.startswith(("tip_", "target_")):
            last = column.split("_", 1)[1]
            out[column] = (
                "rad" if last in ("rx", "ry", "rz", "orientation") else "1" if last.startswith("d") else "length"
            )
    out.update(tracking_error="length", residual="1", sigma_min_J="1", sigma_min_Je="1", det_Je="1")
    return {column: out.get(column, "") for column in table}


def export(log: RecordedLog, output: Path) -> int:
    """Write the table to `output` (its suffix picks the format), atomically; returns the row count.
    A parquet file's schema metadata carries each column's unit, the joints' names, the task and
    xjac's version."""
    suffix = output.suffix.lower()
    if suffix not in FORMATS:
        raise InputError([f"(command line):1:1: -o: {output.name!r}: expected a .csv, .npz or .parquet file"])
    table = columns(log)
    with atomic_output(output) as stream:
        if suffix == ".csv":
            _csv(table, stream)
        elif suffix == ".npz":
            np.savez(stream, **table)  # type: ignore[arg-type]
        else:
            chain = problem_from_log(log).chain
            names = _joint_columns(chain)
            prismatic = list(getattr(chain, "prismatic", ()) or [False] * chain.n)
            metadata = {
                "xjac.units": json.dumps(units(table, names, prismatic)),
                "xjac.joints": json.dumps(list(joint_names(chain))),
                "xjac.task": log.task_text or "",
                "xjac.version": __version__,
            }
            _parquet(table, stream, metadata)
    return len(table["time"])


def _csv(table: dict[str, FloatArray | np.ndarray], stream: BinaryIO) -> None:
    text = io.TextIOWrapper(stream, encoding="utf-8", newline="")
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(table)
    rows = len(table["time"])
    for begin in range(0, rows, CHUNK):  # Python floats of CHUNK rows at a time, not of the whole table
        values = [column[begin : begin + CHUNK].tolist() for column in table.values()]
        for row in zip(*values, strict=True):
            writer.writerow([repr(v) if isinstance(v, float) else v for v in row])
    text.flush()
    text.detach()


def _parquet(table: dict[str, FloatArray | np.ndarray], stream: BinaryIO, metadata: dict[str, str]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrow = pa.table({name: pa.array(column) for name, column in table.items()})
    pq.write_table(arrow.replace_schema_metadata({**(arrow.schema.metadata or {}), **metadata}), stream)
