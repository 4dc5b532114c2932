"""`xjac export`: the table read back with tools we did not write equals the log read by mcap."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tests.conftest import SAMPLE_RUNS, examples, json_messages, run_xjac

XJAC = shutil.which("xjac")


def _export(log: Path, output: Path) -> subprocess.CompletedProcess[str]:
    assert XJAC
    return subprocess.run([XJAC, "export", str(log), "-o", str(output)], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("name", ["switch_timed", "ex3_2_singular", "four_link_line"])
def test_csv_npz_and_parquet_equal_the_log(tmp_path: Path, name: str) -> None:
    log = SAMPLE_RUNS / f"{name}.mcap"
    logged = json_messages(log)
    joints, states = logged["/joint_states"], logged["/xjac/state"]
    n = len(joints[0]["joints"])
    expected = {
        "time": [m["timestamp"]["sec"] + m["timestamp"]["nsec"] * 1e-9 for m in joints],
        **{f"joint{k + 1}": [m["joints"][k]["position"] for m in joints] for k in range(n)},
        **{f"joint{k + 1}_velocity": [m["joints"][k]["velocity"] for m in joints] for k in range(n)},
        "tip_x": [m["tip"][0] for m in states],
        "residual": [m["constraint_residual"] for m in states],
        "sigma_min_Je": [m["sigma_min_Je"] for m in states],
    }
    if "/xjac/accelerations" in logged:
        expected["joint1_acceleration"] = [m["acceleration"][0] for m in logged["/xjac/accelerations"]]
    names = [m["constraint"] for m in states]
    for suffix in ("csv", "npz", "parquet"):
        output = tmp_path / f"{name}.{suffix}"
        done = _export(log, output)
        assert done.returncode == 0, done.stderr
        if suffix == "csv":
            with open(output, newline="") as handle:
                rows = list(csv.DictReader(handle))
            table = {key: [float(row[key]) for row in rows] for key in expected}
            assert [row["constraint"] for row in rows] == names
            numbers = np.loadtxt(output, delimiter=",", skiprows=1, usecols=range(1 + 2 * n))
            np.testing.assert_allclose(numbers[:, 1], expected["joint1"], rtol=0, atol=0)
        elif suffix == "npz":
            with np.load(output) as data:
                table = {key: data[key].tolist() for key in expected}
                assert data["constraint"].tolist() == names
        else:
            read = pq.read_table(output).to_pydict()
            table = {key: read[key] for key in expected}
            assert read["constraint"] == names
        for key, values in expected.items():
            np.testing.assert_allclose(table[key], values, rtol=0, atol=1e-12 if key == "time" else 0, err_msg=key)


@pytest.mark.slow
@settings(max_examples=examples(10, 25), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(0.05, 0.95), st.sampled_from(["csv", "npz"]))
def test_a_damaged_log_exports_what_it_holds_or_nothing(tmp_path: Path, fraction: float, suffix: str) -> None:
    data = (SAMPLE_RUNS / "ex3_2_singular.mcap").read_bytes()
    log = tmp_path / "cut.mcap"
    log.write_bytes(data[: int(len(data) * fraction)])
    output = tmp_path / f"cut.{suffix}"
    output.unlink(missing_ok=True)
    done = _export(log, output)
    assert done.returncode in (0, 3, 4), done.stderr
    assert "Traceback" not in done.stderr
    if done.returncode == 4:
        assert not output.exists()
        [line] = done.stderr.strip().splitlines()
        assert str(log) in line
    else:  # written; exit 3 exactly when something was lost (as analyze says)
        assert output.exists()
        assert (done.returncode == 3) == ("damaged" in done.stderr or "lost" in done.stderr), done.stderr


def test_an_unknown_table_format_is_one_marked_line(tmp_path: Path) -> None:
    done = _export(SAMPLE_RUNS / "ex3_2_singular.mcap", tmp_path / "out.xlsx")
    assert done.returncode == 4
    [line] = done.stderr.strip().splitlines()
    assert line.startswith("(command line):1:1: -o:") and not (tmp_path / "out.xlsx").exists()


def _forged(source: Path, target: Path, shift: float, edit: Any = None) -> None:
    """A copy of a log with joint 1 shifted by `shift` rad in every /joint_states message (the tip and
    tracking error left as logged), written by mcap's own writer with the original attachments.
    `edit(topic, k, data, log_time)`, when given, returns each message's (data, log_time) instead."""
    from mcap.reader import make_reader
    from mcap.writer import Writer

    with open(source, "rb") as stream, open(target, "wb") as out:
        reader = make_reader(stream)
        writer = Writer(out)
        writer.start(library="forger")
        for attachment in reader.iter_attachments():
            writer.add_attachment(
                attachment.log_time, attachment.create_time, attachment.name, attachment.media_type, attachment.data
            )
        for metadata in reader.iter_metadata():
            writer.add_metadata(metadata.name, metadata.metadata)
        schemas, channels, counts = {}, {}, {}
        for schema, channel, message in reader.iter_messages():
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id]
                )
            data, time = message.data, message.log_time
            if channel.topic == "/joint_states" and shift:
                payload = json.loads(data)
                payload["joints"][0]["position"] += shift
                data = json.dumps(payload).encode()
            if edit is not None:
                k = counts[channel.topic] = counts.get(channel.topic, -1) + 1
                data, time = edit(channel.topic, k, data, time)
            writer.add_message(channels[channel.id], time, data, time, message.sequence)
        writer.finish()


def _huge_joint(topic: str, k: int, data: bytes, time: int) -> tuple[bytes, int]:
    """Joint 1 of the 5th sample written as the integer 10**400 (valid JSON; no float holds it)."""
    if topic == "/joint_states" and k == 5:
        payload = json.loads(data)
        payload["joints"][0]["position"] = 10**400
        data = json.dumps(payload).encode()
    return data, time


def _late(topic: str, k: int, data: bytes, time: int) -> tuple[bytes, int]:
    """Every message 2e16 ns later (past 2**53 ns, where seconds in a double lose nanoseconds)."""
    return data, time + 2 * 10**16


def test_a_joint_beyond_every_float_is_a_loss_not_a_traceback(tmp_path: Path) -> None:
    forged = tmp_path / "huge.mcap"
    _forged(SAMPLE_RUNS / "ex3_2_class4_obstacle.mcap", forged, 0.0, _huge_joint)
    done = _export(forged, tmp_path / "huge.csv")
    assert done.returncode == 3, done.stderr
    assert "Traceback" not in done.stderr and "not a JSON object" in done.stderr
    with (tmp_path / "huge.csv").open() as stream:
        assert len(list(csv.DictReader(stream))) == 350  # of 351: the damaged sample left out
    analyzed = run_xjac("analyze", str(forged), "--json")
    assert analyzed.returncode == 3 and "Traceback" not in analyzed.stderr
    assert json.loads(analyzed.stdout)["losses"]


def test_times_past_2_to_the_53_ns_export_every_row(tmp_path: Path) -> None:
    """Rows are matched by their exact log times: before, seconds * 1e9 rounded missed them (KeyError)."""
    late = tmp_path / "late.mcap"
    _forged(SAMPLE_RUNS / "ex3_2_class4_obstacle.mcap", late, 0.0, _late)
    done = _export(late, tmp_path / "late.csv")
    assert done.returncode == 0, done.stderr
    with (tmp_path / "late.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 351 and float(rows[0]["time"]) == 2e7


def test_a_forged_log_exports_the_joints_own_tips_and_exits_3(tmp_path: Path) -> None:
    forged = tmp_path / "forged.mcap"
    _forged(SAMPLE_RUNS / "ex3_2_class4_obstacle.mcap", forged, 0.3)
    table = tmp_path / "forged.csv"
    done = _export(forged, table)
    assert done.returncode == 3, done.stderr
    assert "contradicts the logged joints" in done.stderr
    import numpy as np

    from xjac.kinematics.chain import Chain, fk

    with table.open() as stream:
        rows = list(csv.DictReader(stream))
    joints = np.array([[float(r[f"joint{k}"]) for k in (1, 2, 3)] for r in rows])
    tips = np.array([[float(r["tip_x"]), float(r["tip_y"])] for r in rows])
    np.testing.assert_allclose(tips, fk(Chain(np.ones(3)), joints), atol=1e-12)  # consistent with the joints
    targets = np.array([[float(r["target_x"]), float(r["target_y"])] for r in rows])
    errors = np.array([float(r["tracking_error"]) for r in rows])
    np.testing.assert_allclose(errors, np.linalg.norm(tips - targets, axis=1), atol=1e-12)


def test_an_honest_log_exports_exactly_and_exits_0(tmp_path: Path) -> None:
    copy = tmp_path / "honest.mcap"
    _forged(SAMPLE_RUNS / "ex3_2_class4_obstacle.mcap", copy, 0.0)
    done = _export(copy, tmp_path / "honest.csv")
    assert done.returncode == 0, done.stderr


HOSTILE = st.sampled_from([10**400, -(10**30), 1e308, -1e308, True, None, "0.5", [], [[1.0]], {"x": 1}, 2**64])


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    st.sampled_from(["/joint_states", "/xjac/state"]),
    st.integers(0, 350),
    st.sampled_from(["position", "velocity", "tip", "target", "tracking_error", "sigma_min_Je", "timestamp"]),
    HOSTILE,
)
@example("/xjac/state", 0, "tip", 1e308)  # CI's draw: one bad tip made the whole table 'nothing exported' (exit 4)
def test_random_forged_values_export_cleanly(tmp_path: Path, topic: str, sample: int, key: str, value: Any) -> None:
    """One field of one message replaced by a hostile JSON value: export ends 3 (the sample is a loss,
    or the value contradicts the joints) or 0 where the field is not one the table reads (the stamp),
    never 1, never a traceback, and a table only of finite numbers."""

    touched = []

    def edit(name: str, k: int, data: bytes, time: int) -> tuple[bytes, int]:
        if name != topic or k != sample:
            return data, time
        payload = json.loads(data)
        if topic == "/joint_states" and key in ("position", "velocity"):
            payload["joints"][sample % 3][key] = value
        elif key in payload:
            payload[key] = value
        else:
            return data, time
        touched.append(key)
        return json.dumps(payload).encode(), time

    from typer.testing import CliRunner

    from cli.main import app

    forged = tmp_path / "forged.mcap"
    _forged(SAMPLE_RUNS / "ex3_2_class4_obstacle.mcap", forged, 0.0, edit)
    table = tmp_path / "forged.csv"
    table.unlink(missing_ok=True)
    done = CliRunner().invoke(app, ["export", str(forged), "-o", str(table)])  # in-process: many draws
    assert done.exception is None or isinstance(done.exception, SystemExit), done.exception
    assert done.exit_code in (0, 3), done.stderr
    read = table.read_text()
    assert "nan" not in read.lower() and "inf" not in read.lower()
    rows = read.strip().splitlines()[1:]
    if done.exit_code == 0:
        assert touched in ([], ["timestamp"]) and len(rows) == 351, done.stderr
