"""Output and input files that no run can turn against the user: planted symlinks, special
files, concurrent runs, output = input, unwritable places, a full disk, tasks read from pipes.
All through the installed console script, on real files."""

from __future__ import annotations

import hashlib
import json
import os
import resource
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import TASKS

SCRIPT = shutil.which("xjac") or str(Path(sys.executable).with_name("xjac"))
TASK = TASKS / "ex3_2_class4_obstacle.yaml"


def xjac(*args: str, **kwargs: object) -> subprocess.CompletedProcess[str]:
    result = subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=120, **kwargs)  # type: ignore[call-overload]
    assert "Traceback" not in result.stderr, result.stderr
    return result


def one_line(result: subprocess.CompletedProcess[str]) -> str:
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    return lines[0]


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".partial"))


def test_a_planted_partial_symlink_redirects_nothing(tmp_path: Path) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (tmp_path / "x.mcap.partial").symlink_to(victim)
    result = xjac("plan", str(TASK), "-o", str(tmp_path / "x.mcap"))
    assert result.returncode == 0
    assert victim.read_text() == "precious"
    assert (tmp_path / "x.mcap").is_file() and not (tmp_path / "x.mcap").is_symlink()


def test_a_symlinked_output_is_replaced_by_a_file_not_written_through(tmp_path: Path) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (tmp_path / "x.mcap").symlink_to(victim)
    assert xjac("plan", str(TASK), "-o", str(tmp_path / "x.mcap")).returncode == 0
    assert victim.read_text() == "precious" and not (tmp_path / "x.mcap").is_symlink()


def test_dev_null_stays_a_device(tmp_path: Path) -> None:
    result = xjac("plan", str(TASK), "-o", "/dev/null")
    assert result.returncode == 0
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_a_fifo_as_output_is_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "out.mcap"
    os.mkfifo(fifo)
    result = xjac("plan", str(TASK), "-o", str(fifo))
    assert result.returncode == 4 and "not a regular file" in one_line(result)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_two_runs_with_the_same_output_both_succeed_and_leave_one_whole_log(tmp_path: Path) -> None:
    out = tmp_path / "same.mcap"
    runs = [
        subprocess.Popen([SCRIPT, "plan", str(TASK), "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        for _ in range(3)
    ]
    outputs = [run.communicate(timeout=120) for run in runs]
    assert [run.returncode for run in runs] == [0, 0, 0], outputs
    assert leftovers(tmp_path) == []
    analyzed = xjac("analyze", str(out), "--json")
    assert analyzed.returncode == 0 and json.loads(analyzed.stdout)["losses"] == []


def test_the_output_cannot_be_the_task_file(tmp_path: Path) -> None:
    task = tmp_path / "task.yaml"
    task.write_text(TASK.read_text())
    result = xjac("plan", str(task), "-o", str(task))
    assert result.returncode == 4 and "is the input file" in one_line(result)
    assert task.read_text() == TASK.read_text()
    (tmp_path / "link.yaml").symlink_to(task)
    assert xjac("plan", str(task), "-o", str(tmp_path / "link.yaml")).returncode == 4


@pytest.mark.parametrize("output", ["", ".", "{tmp}", "{tmp}/missing/x.mcap", "{tmp}/"])
def test_output_paths_that_are_not_files_are_one_line_exit_4(tmp_path: Path, output: str) -> None:
    result = xjac("plan", str(TASK), "-o", output.format(tmp=tmp_path))
    assert result.returncode == 4
    one_line(result)
    assert leftovers(tmp_path) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_one_line_exit_4(tmp_path: Path) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        result = xjac("plan", str(TASK), "-o", str(folder / "x.mcap"))
        assert result.returncode == 4 and "not writable" in one_line(result)
    finally:
        folder.chmod(0o700)


def _file_size_limit(limit: int) -> object:
    def apply() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_a_full_disk_is_one_line_exit_4_and_keeps_the_existing_log(tmp_path: Path) -> None:
    out = tmp_path / "x.mcap"
    out.write_bytes(b"the previous log")
    result = xjac("plan", str(TASK), "-o", str(out), preexec_fn=_file_size_limit(20_000))
    assert result.returncode == 4 and "cannot be written" in one_line(result)
    assert out.read_bytes() == b"the previous log"
    assert leftovers(tmp_path) == []


def xjac_plan_once(tmp_path: Path) -> str:
    probe = tmp_path / "probe" / "p.mcap"
    probe.parent.mkdir()
    assert xjac("plan", str(TASK), "-o", str(probe)).returncode == 0
    return str(probe)


def test_plot_into_a_missing_folder_or_onto_a_folder_is_exit_4(tmp_path: Path) -> None:
    log = xjac_plan_once(tmp_path)
    for target in (tmp_path / "missing" / "p.png", tmp_path):
        result = xjac("analyze", log, "--plot", str(target))
        assert result.returncode == 4
        one_line(result)


def test_a_task_read_from_a_pipe_is_read_once_and_recorded_whole(tmp_path: Path) -> None:
    out = tmp_path / "piped.mcap"
    text = TASK.read_bytes()
    result = xjac("plan", "/dev/stdin", "-o", str(out), "--json", input=text.decode())
    assert result.returncode == 0, result.stderr
    from xjac.recording.reader import read_log

    log = read_log(out)
    assert log.task_bytes == text
    assert log.metadata["task_sha256"] == hashlib.sha256(text).hexdigest()


@pytest.mark.parametrize(
    ("module", "args"),
    [("rosbags", ["plan", str(TASK), "--ros2"]), ("matplotlib", ["analyze", "LOG", "--plot", "p.png"])],
    ids=["ros2", "plot"],
)
def test_an_option_without_its_extra_is_a_usage_error_before_any_work(
    tmp_path: Path, module: str, args: list[str]
) -> None:
    blocked = tmp_path / "blocked" / module
    blocked.mkdir(parents=True)
    (blocked / "__init__.py").write_text("raise ImportError('not installed (blocked by the test)')\n")
    log = xjac_plan_once(tmp_path)
    args = [log if a == "LOG" else a for a in args]
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "blocked")}
    result = (
        xjac(*args, "-o", str(tmp_path / "x.mcap"), env=env)
        if module == "mcap_ros2"
        else xjac(*args, env=env, cwd=tmp_path)
    )
    assert result.returncode == 2
    line = one_line(result)
    assert "pip install -e" in line and "[" in line
    assert not (tmp_path / "x.mcap").exists() and not (tmp_path / "p.png").exists()
