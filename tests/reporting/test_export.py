"""`xjac export`: the table read back with tools we did not write equals the log read by mcap."""

from __future__ import annotations

import csv
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import SAMPLE_RUNS, json_messages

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
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.floats(0.05, 0.95), st.sampled_from(["csv", "npz"]))
def test_a_damaged_log_exports_what_it_holds_or_nothing(tmp_path: Path, fraction: float, suffix: str) -> None:
    data = (SAMPLE_RUNS / "ex3_2_singular.mcap").read_bytes()
    log = tmp_path / "cut.mcap"
    log.write_bytes(data[: int(len(data) * fraction)])
    output = tmp_path / f"cut.{suffix}"
    output.unlink(missing_ok=True)
    done = _export(log, output)
    assert done.returncode in (0, 4), done.stderr
    assert "Traceback" not in done.stderr
    if done.returncode == 4:
        assert not output.exists()
        [line] = done.stderr.strip().splitlines()
        assert str(log) in line
    else:
        assert output.exists()


def test_an_unknown_table_format_is_one_marked_line(tmp_path: Path) -> None:
    done = _export(SAMPLE_RUNS / "ex3_2_singular.mcap", tmp_path / "out.xlsx")
    assert done.returncode == 4
    [line] = done.stderr.strip().splitlines()
    assert line.startswith("(command line):1:1: -o:") and not (tmp_path / "out.xlsx").exists()
