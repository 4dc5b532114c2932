"""`xjac` end to end: typer's CliRunner and the installed console script, logs read back."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import TASKS, run_xjac

runner = CliRunner()


def read_mcap(path: Path) -> dict:
    """Read a log with the mcap library itself (not xjac's reader)."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        header = reader.get_header()
        topics: dict[str, list] = {}
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            topics.setdefault(channel.topic, []).append((message.log_time, json.loads(message.data)))
        attachments = {a.name: (a.media_type, a.data) for a in reader.iter_attachments()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return {"library": header.library, "topics": topics, "attachments": attachments, "metadata": metadata}


def test_plan_through_clirunner_writes_a_log_and_one_json_document(tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    result = runner.invoke(app, ["plan", str(TASKS / "ex3_2_class4_obstacle.yaml"), "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["status"] == "completed" and report["samples"] == 351
    assert report["max_tracking_error"] < 1e-9 and report["max_constraint_residual"] < 1e-9
    log = read_mcap(out)
    assert log["library"].startswith("xjac ")
    states = log["topics"]["/joint_states"]
    assert len(states) == 351 and states[0][0] == 0  # the log-time base is 0
    assert [joint["name"] for joint in states[-1][1]["joints"]] == ["joint1", "joint2", "joint3"]
    assert len(log["topics"]["/xjac/state"]) == 351
    media, text = log["attachments"]["task.yaml"]
    assert media == "application/yaml" and text == (TASKS / "ex3_2_class4_obstacle.yaml").read_bytes()
    assert json.loads(log["attachments"]["task.resolved.json"][1])["settings"]["rate"] == 100
    meta = log["metadata"]["xjac"]
    assert meta["method"] == "extended_jacobian" and json.loads(meta["settings"])["on_singularity"] == "stop"
    assert len(meta["task_sha256"]) == 64


def test_a_singularity_stop_exits_3_and_still_writes_a_valid_log(tmp_path: Path) -> None:
    out = tmp_path / "cc.mcap"
    result = runner.invoke(app, ["plan", str(TASKS / "ex3_1_closed_chain.yaml"), "-o", str(out), "--json"])
    assert result.exit_code == 3
    report = json.loads(result.stdout)
    [hit] = report["singularities"]
    assert hit["kind"] == "algorithmic" and abs(hit["time"] - 1.0) < 1e-6
    assert set(hit) >= {"time", "kind", "joints", "tip", "sigma_min_J", "sigma_min_Je", "constraint"}
    log = read_mcap(out)
    [event] = [payload for _, payload in log["topics"]["/xjac/events"] if payload["kind"] == "singularity"]
    assert event["singularity_kind"] == "algorithmic"
    assert any("algorithmic singularity" in payload["message"] for _, payload in log["topics"]["/log"])


def test_default_output_is_the_task_stem_in_the_current_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["plan", str(TASKS / "four_link_line.yaml")])
    assert result.exit_code == 0
    assert (tmp_path / "four_link_line.mcap").is_file()
    assert not list(tmp_path.glob("*.partial"))
    assert result.stdout == ""  # without --json stdout stays empty: the summary went to stderr


def test_no_log_plans_and_reports_but_writes_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    task = str(TASKS / "ex3_1_closed_chain.yaml")
    result = runner.invoke(app, ["plan", task, "--no-log", "--json"])
    assert result.exit_code == 3  # the verdict is the same with or without the log
    report = json.loads(result.stdout)
    assert report["output"] is None and report["singularities"][0]["kind"] == "algorithmic"
    assert list(tmp_path.iterdir()) == []
    with_log = json.loads(runner.invoke(app, ["plan", task, "-o", str(tmp_path / "a.mcap"), "--json"]).stdout)
    assert {**with_log, "output": None} == report
    for extra in (["-o", "x.mcap"], ["--ros2"]):
        result = runner.invoke(app, ["plan", task, "--no-log", *extra])
        assert result.exit_code == 2 and "--no-log" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.mcap"]


def test_check_prints_the_resolved_task_and_schema_prints_json_schema() -> None:
    result = runner.invoke(app, ["check", str(TASKS / "ex3_1_manipulability.yaml"), "--json"])
    assert result.exit_code == 0
    resolved = json.loads(result.stdout)
    assert resolved["settings"]["passage_speed"] == 2.0 and resolved["redundancy"]["active"] == "manip"
    result = runner.invoke(app, ["schema"])
    schema = json.loads(result.stdout)
    kinds = {ref["$ref"].rsplit("/", 1)[1] for ref in schema["anyOf"]}  # a planar or a URDF task
    assert kinds == {"Task", "SpatialTask"}
    for kind in kinds:
        assert "mechanism" in schema["$defs"][kind]["properties"] and "mechanism" in schema["$defs"][kind]["required"]


def test_the_installed_console_script(tmp_path: Path) -> None:
    out = tmp_path / "m.mcap"
    done = run_xjac("plan", str(TASKS / "ex3_1_manipulability.yaml"), "-o", str(out), "--json")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["status"] == "completed"
    assert "ex3_1_manipulability: completed" in done.stderr
    assert len(read_mcap(out)["topics"]["/joint_states"]) == 651
    done = run_xjac("--help", timeout=60)
    assert done.returncode == 0 and "plan" in done.stdout


def test_an_existing_output_survives_a_bad_task(tmp_path: Path) -> None:
    out = tmp_path / "keep.mcap"
    out.write_bytes(b"precious")
    bad = tmp_path / "bad.yaml"
    bad.write_text("mechanism: {links: [1.0]}\n")
    result = runner.invoke(app, ["plan", str(bad), "-o", str(out)])
    assert result.exit_code == 4
    assert out.read_bytes() == b"precious"
    assert not list(tmp_path.glob("*.partial"))


def _on_a_terminal(*args: str, timeout: float = 120) -> tuple[int, bytes, bytes]:
    """`xjac ARGS...` through the installed console script with stderr on a pseudo-terminal (as a
    user at a shell sees it) and stdout piped: (exit code, stdout, what the terminal showed)."""
    import os
    import pty
    import select
    import subprocess
    import time

    from tests.conftest import SCRIPT

    master, slave = pty.openpty()
    env = {**os.environ, "COLUMNS": "200", "TERM": "xterm"}
    process = subprocess.Popen([SCRIPT, *args], stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    shown, deadline = [], time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 1.0)
        if not ready:
            if process.poll() is not None:
                break
            continue
        try:
            data = os.read(master, 65536)
        except OSError:  # the terminal closed with the process
            break
        if not data:
            break
        shown.append(data)
    os.close(master)
    assert process.stdout is not None
    with process.stdout:
        out = process.stdout.read()
    return process.wait(timeout=max(1.0, deadline - time.monotonic())), out, b"".join(shown)


@pytest.mark.parametrize("command", ["analyze", "export"])
def test_analyze_and_export_show_progress_on_a_terminal_and_keep_stdout_data(tmp_path: Path, command: str) -> None:
    """A log of a million samples takes minutes to read: on a terminal the step being done is shown
    on stderr (what it reads, with the log's size, then what it checks or writes); stdout still holds
    only the data, and piped stderr gets no progress at all."""
    from tests.conftest import SAMPLE_RUNS

    log = SAMPLE_RUNS / "panda_pose.mcap"
    extra = ["--json"] if command == "analyze" else ["-o", str(tmp_path / "out.csv")]
    code, out, shown = _on_a_terminal(command, str(log), *extra)
    assert code == 0, shown
    assert f"reading {log} (".encode() in shown and b" MB)" in shown
    assert (b"checking the trajectory" if command == "analyze" else b"writing " + str(tmp_path).encode()) in shown
    if command == "analyze":
        assert json.loads(out)["verdict"] == "ok"
    else:
        assert out == b"" and (tmp_path / "out.csv").is_file()
    piped = run_xjac(command, str(log), *(extra if command == "analyze" else ["-o", str(tmp_path / "b.csv")]))
    assert piped.returncode == 0 and "reading" not in piped.stderr
