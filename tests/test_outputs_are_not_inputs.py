"""No command replaces a file it reads (issue 35): every output is checked against every input,
the task, its URDF, a sweep file, its base task, the journal, through links too, before any work.

On 89ac4f7 `plan -o arm.urdf`, a link to it, `--ros2` whose bag is the URDF, `compare -o` and
`--plot` replaced the URDF (only the task file itself was refused); a sweep file given as its own
journal was deleted; a sweep named `../precious` wrote outside the folder."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, run_xjac


def _urdf_task(folder: Path) -> tuple[Path, Path]:
    (folder / "robots").mkdir()
    shutil.copy(TASKS / "robots" / "panda.urdf", folder / "robots" / "panda.urdf")
    task = folder / "panda_line.yaml"
    shutil.copy(TASKS / "panda_line.yaml", task)
    return task, folder / "robots" / "panda.urdf"


def _refused(result: object, before: dict[Path, bytes]) -> None:
    assert result.returncode == 4, result.stderr  # type: ignore[attr-defined]
    lines = result.stderr.strip().splitlines()  # type: ignore[attr-defined]
    assert len(lines) == 1 and "is the input file" in lines[0] and "Traceback" not in result.stderr  # type: ignore[attr-defined]
    for path, data in before.items():
        assert path.read_bytes() == data, f"{path} was changed"


@pytest.mark.parametrize(
    ("command", "output"),
    [
        (["plan"], "-o robots/panda.urdf"),
        (["plan"], "-o urdf.mcap"),  # a link to the URDF
        (["plan", "--ros2"], "-o bag.mcap"),  # bag.ros2.mcap is a link to the URDF
        (["compare"], "-o urdf.csv"),
        (["compare"], "--plot urdf.mcap"),
    ],
)
def test_no_output_replaces_the_urdf_a_task_reads(tmp_path: Path, command: list[str], output: str) -> None:
    task, urdf = _urdf_task(tmp_path)
    for name in ("urdf.mcap", "urdf.csv", "bag.ros2.mcap"):
        (tmp_path / name).symlink_to(urdf)
    before = {urdf: urdf.read_bytes(), task: task.read_bytes()}
    option, target = output.split()
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        result = run_xjac(*command, str(task.name), option, target)
    finally:
        os.chdir(here)
    _refused(result, before)


def test_a_planar_task_is_not_replaced_through_a_link(tmp_path: Path) -> None:
    task = tmp_path / "task.yaml"
    shutil.copy(TASKS / "ex3_2_class4_obstacle.yaml", task)
    (tmp_path / "log.mcap").symlink_to(task)
    before = {task: task.read_bytes()}
    _refused(run_xjac("plan", str(task), "-o", str(tmp_path / "log.mcap")), before)
    _refused(run_xjac("compare", str(task), "--plot", str(tmp_path / "log.mcap")), before)


def test_compare_writes_a_table_only_under_a_table_suffix(tmp_path: Path) -> None:
    result = run_xjac("compare", str(TASKS / "ex3_2_class4_obstacle.yaml"), "-o", str(tmp_path / "x.urdf"))
    assert result.returncode == 4 and "expected a .csv or .parquet file" in result.stderr
    assert not (tmp_path / "x.urdf").exists()


def _sweep(folder: Path, name: str = "s", extra: str = "") -> Path:
    task, _ = _urdf_task(folder)
    sweep = folder / f"{name}.yaml"
    sweep.write_text(f"{extra}base: {task.name}\naxes:\n  - field: settings.rate\n    values: [50, 100]\n")
    return sweep


def test_a_sweep_never_replaces_its_inputs_or_deletes_itself_as_a_journal(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path)
    urdf = tmp_path / "robots" / "panda.urdf"
    (tmp_path / "urdf.csv").symlink_to(urdf)
    own = tmp_path / "t.csv.journal"  # the sweep file named as the journal of -o t.csv
    shutil.copy(sweep, own)
    before = {p: p.read_bytes() for p in (sweep, urdf, own, tmp_path / "panda_line.yaml")}
    _refused(run_xjac("sweep", str(sweep), "-o", str(tmp_path / "urdf.csv")), before)
    _refused(run_xjac("sweep", str(own), "-o", str(tmp_path / "t.csv")), before)


def test_a_sweep_name_is_a_plain_name(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path, extra="name: ../precious\n")
    result = run_xjac("sweep", str(sweep))
    assert result.returncode == 4 and result.stderr.count("\n") == 1, result.stderr
    assert f"{sweep}:1:" in result.stderr and "expected a plain name" in result.stderr
    assert not (tmp_path.parent / "precious.csv").exists()


def test_sweep_logs_that_are_no_folder_are_refused_before_work(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path)
    (tmp_path / "afile").write_text("x")
    (tmp_path / "dangling").symlink_to(tmp_path / "nothing")
    (tmp_path / "logs" / "1.mcap").mkdir(parents=True)
    for logs, why in (("afile", "is not a folder"), ("dangling", "is a link to nothing"), ("logs", "is a folder")):
        result = run_xjac("sweep", str(sweep), "-o", str(tmp_path / "t.csv"), "--logs", str(tmp_path / logs))
        assert result.returncode == 4 and why in result.stderr and "Traceback" not in result.stderr, result.stderr
        assert not (tmp_path / "t.csv").exists()


def test_a_tls_scheduler_without_tls_settings_is_one_line(tmp_path: Path) -> None:
    result = run_xjac("sweep", str(_sweep(tmp_path)), "--scheduler", "tls://127.0.0.1:1")
    assert result.returncode == 4 and "--scheduler" in result.stderr and "Traceback" not in result.stderr


KINDS = ("fresh", "task", "urdf", "link-task", "link-urdf", "hard-urdf")


@pytest.mark.slow
@settings(max_examples=12, deadline=None)
@given(kind=st.sampled_from(KINDS), command=st.sampled_from(["plan", "plan --ros2", "compare -o", "compare --plot"]))
def test_random_outputs_against_the_inputs(tmp_path_factory: pytest.TempPathFactory, kind: str, command: str) -> None:
    """An output is refused exactly when it is one of the inputs (by any name); then nothing changes."""
    folder = tmp_path_factory.mktemp("io")
    task, urdf = _urdf_task(folder)
    suffix = ".csv" if command == "compare -o" else ".png" if command == "compare --plot" else ".mcap"
    target = folder / f"out{suffix}"
    if kind in ("task", "urdf"):
        target = task if kind == "task" else urdf
    elif kind.startswith("link"):
        target.symlink_to(task if kind == "link-task" else urdf)
    elif kind == "hard-urdf":
        os.link(urdf, target)
    before = {urdf: urdf.read_bytes(), task: task.read_bytes()}
    words = command.split()
    option = ["-o", str(target)] if words[0] == "plan" else [words[1], str(target)]
    result = run_xjac(words[0], str(task), *option, *words[1:] if words[0] == "plan" else [], timeout=300)
    if kind == "fresh":
        assert result.returncode == 0, result.stderr
        assert target.stat().st_size > 0
    elif command == "compare -o" and target.suffix != ".csv":
        assert result.returncode == 4 and "expected a .csv or .parquet file" in result.stderr
    else:
        _refused(result, before)
    for path, data in before.items():
        assert path.read_bytes() == data


def _joint_states(path: Path) -> int:
    from mcap.reader import make_reader

    with path.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics is not None
    counts = summary.statistics.channel_message_counts
    return next(counts[c.id] for c in summary.channels.values() if c.topic == "/joint_states")


def test_two_ros2_plans_on_one_output_commit_whole_pairs(tmp_path: Path) -> None:
    """On 89ac4f7 both staged the bag under one fixed name: 5 of 7 pairs ended in a traceback, and
    a winner could commit the other's bag beside its own log. Two rates tell the runs apart."""
    import subprocess

    from tests.conftest import SCRIPT

    task, _ = _urdf_task(tmp_path)
    slow = tmp_path / "slow.yaml"
    assert "rate: 100" in task.read_text()
    slow.write_text(task.read_text().replace("rate: 100", "rate: 120"))
    target = tmp_path / "both.mcap"
    for _ in range(3):
        runs = [
            subprocess.Popen(
                [SCRIPT, "plan", str(t), "-o", str(target), "--ros2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
            )
            for t in (task, slow)
        ]
        for run in runs:
            _, err = run.communicate(timeout=300)
            assert run.returncode == 0 and b"Traceback" not in err, err.decode()
        assert _joint_states(target) == _joint_states(target.with_name("both.ros2.mcap"))
        assert not list(tmp_path.glob(".*staged")) and not list(tmp_path.glob(".*partial"))
