"""Outputs name a URDF's joints by the URDF's names (issue 36): messages and violations say
`joint 4 (wrist_1_joint)` and carry `joint` in JSON, export columns are the joint names, the
Foxglove layout's plots and the analyze plot's legends too. Planar chains keep joint1/theta1."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import yaml

from tests.conftest import TASKS, run_xjac

UR5 = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]


def _ur5_leaving_its_limits(folder: Path) -> Path:
    """The drill tilted far to one side: the UR5's wrist 1 leaves its limits (a violation, exit 3)."""
    shutil.copytree(TASKS / "robots", folder / "robots")
    task = yaml.safe_load((TASKS / "ur5_drill.yaml").read_text())
    task["path"]["segments"][0]["direction"] = {"to": [1, 0, -0.1]}
    path = folder / "tilted.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    return path


def test_a_urdf_joint_violation_names_the_urdf_joint(tmp_path: Path) -> None:
    task = _ur5_leaving_its_limits(tmp_path)
    log = tmp_path / "tilted.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json")
    assert done.returncode == 3, done.stderr
    report = json.loads(done.stdout)
    limits = [v for v in report["violations"] if v["kind"] == "joint_limit"]
    assert limits, report["violations"]
    for violation in limits:
        k = int(violation["where"].split()[1])
        assert violation["joint"] == UR5[k - 1] and violation["where"] == f"joint {k} ({UR5[k - 1]})"
    assert any(
        f"({UR5[int(v['where'].split()[1]) - 1]}) leaves its limits" in e["message"]
        for v in limits
        for e in report["events"]
    )
    analyzed = json.loads(run_xjac("analyze", str(log), "--json").stdout)
    assert [v["joint"] for v in analyzed["violations"] if v["kind"] == "joint_limit"] == [v["joint"] for v in limits]
    table = tmp_path / "tilted.csv"
    assert run_xjac("export", str(log), "-o", str(table)).returncode == 0
    with table.open() as stream:
        header = next(csv.reader(stream))
    assert header[1:7] == UR5 and header[7:13] == [f"{name}_velocity" for name in UR5]
    layout = tmp_path / "layout.json"
    assert run_xjac("layout", str(log), "-o", str(layout)).returncode == 0
    text = layout.read_text()
    assert all(f"{name} [rad]" in text for name in UR5) and "theta1 [rad]" not in text


def test_a_planar_chain_keeps_its_numbered_joints(tmp_path: Path) -> None:
    from tests.conftest import SAMPLE_RUNS

    table = tmp_path / "planar.csv"
    assert run_xjac("export", str(SAMPLE_RUNS / "ex3_2_singular.mcap"), "-o", str(table)).returncode == 0
    with table.open() as stream:
        header = next(csv.reader(stream))
    assert header[1:4] == ["joint1", "joint2", "joint3"]
    report = json.loads(run_xjac("plan", str(TASKS / "pick_and_place_limits.yaml"), "--no-log", "--json").stdout)
    assert all("joint" not in v for v in report["violations"])


def test_a_parquet_export_carries_units_joint_names_the_task_and_the_version(tmp_path: Path) -> None:
    """(issue 36) Columns grouped by quantity (tip x, y, z, then the target's), and the parquet
    schema metadata says each column's unit, the joints' names, the task and xjac's version."""
    import pyarrow.parquet as pq

    from xjac.version import __version__

    log = tmp_path / "drill.mcap"
    assert run_xjac("plan", str(TASKS / "ur5_drill.yaml"), "-o", str(log)).returncode == 0
    table = tmp_path / "drill.parquet"
    assert run_xjac("export", str(log), "-o", str(table)).returncode == 0
    read = pq.read_table(table)
    names = read.column_names
    first = names.index("tip_x")
    assert names[first : first + 12] == [
        *(f"tip_{a}" for a in "xyz"),
        *(f"target_{a}" for a in "xyz"),
        *(f"tip_d{a}" for a in "xyz"),
        *(f"target_d{a}" for a in "xyz"),
    ]
    metadata = read.schema.metadata
    units = json.loads(metadata[b"xjac.units"])
    assert set(units) == set(names)
    assert units["shoulder_pan_joint"] == "rad" and units["shoulder_pan_joint_velocity"] == "rad/s"
    assert units["tip_x"] == "length" and units["tip_dz"] == "1" and units["time"] == "s"
    assert json.loads(metadata[b"xjac.joints"]) == UR5
    assert metadata[b"xjac.task"].decode() == (TASKS / "ur5_drill.yaml").read_text()
    assert metadata[b"xjac.version"].decode() == __version__
