"""`xjac compare` through the console script: one table of every method from one start."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import yaml

from tests.conftest import TASKS, run_xjac, write


@pytest.fixture
def three_laps(tmp_path: Path) -> Path:
    task = yaml.safe_load((TASKS / "laps_ex3_1.yaml").read_text())
    task["path"]["laps"] = 3
    return write(tmp_path, "laps.yaml", yaml.safe_dump(task, sort_keys=False))


def test_compare_prints_one_row_per_method_from_one_start(three_laps: Path, tmp_path: Path) -> None:
    table, picture = tmp_path / "cmp.csv", tmp_path / "cmp.png"
    done = run_xjac("compare", str(three_laps), "--json", "-o", str(table), "--plot", str(picture), timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    rows = {row["method"]: row for row in report["methods"]}
    assert list(rows) == ["extended_jacobian", "pseudoinverse", "gradient_projection", "damped_least_squares"]
    ours = rows["extended_jacobian"]
    assert ours["verdict"] == "ok" and ours["cyclic"] and ours["drift_last_return"] <= 1e-12
    assert rows["pseudoinverse"]["drift_last_return"] > 1e-3  # measured, as the docs show
    assert rows["pseudoinverse"]["max_constraint_residual"] > 1e-3  # off the optimum the extended Jacobian holds
    with table.open() as stream:
        written = list(csv.DictReader(stream))
    assert [row["method"] for row in written] == list(rows)
    assert float(written[0]["drift_last_return"]) == ours["drift_last_return"]
    import matplotlib.image

    image = matplotlib.image.imread(picture)
    assert image.shape[:2] == (700, 1400)
    assert image[..., :3].std() > 0.05  # not blank


def test_every_method_starts_from_the_same_joints(three_laps: Path) -> None:
    """The compared plans share their first sample (the task's own solved start)."""
    from xjac.sweep.compare import compare
    from xjac.task.entry import load_task

    problem = load_task(three_laps).problem
    result = compare(problem, str(three_laps), ("extended_jacobian", "pseudoinverse"))
    first = [run.theta[0].tolist() for run in result.runs if run is not None]
    assert first[0] == first[1] == list(result.start)


def test_methods_are_checked_and_gradient_projection_needs_an_optimal_constraint(tmp_path: Path) -> None:
    done = run_xjac("compare", str(TASKS / "laps_ex3_1.yaml"), "--methods", "pinv")
    assert done.returncode == 4 and "--methods" in done.stderr and "Traceback" not in done.stderr
    task = yaml.safe_load((TASKS / "ex3_1_manipulability.yaml").read_text())
    task["redundancy"]["active"] = "equal23"
    path = write(tmp_path, "equal.yaml", yaml.safe_dump(task, sort_keys=False))
    done = run_xjac("compare", str(path), "--json", "--methods", "extended_jacobian,gradient_projection")
    assert done.returncode == 0, done.stderr
    rows = json.loads(done.stdout)["methods"]
    assert rows[1]["verdict"] == "not applicable" and "optimal" in rows[1]["status"]


@pytest.mark.slow
def test_compare_on_dask_workers_gives_the_same_table(three_laps: Path) -> None:
    here = json.loads(run_xjac("compare", str(three_laps), "--json", timeout=300).stdout)["methods"]
    there = json.loads(run_xjac("compare", str(three_laps), "--json", "--workers", "2", timeout=300).stdout)["methods"]
    for a, b in zip(here, there, strict=True):
        assert {k: v for k, v in a.items() if k != "wall_time_s"} == {k: v for k, v in b.items() if k != "wall_time_s"}
