"""Logs: Foxglove topics, zstd chunks and CRCs, crash safety, recovery of damaged logs, --ros2."""

from __future__ import annotations

import json
import math
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import SAMPLE_RUNS, TASKS, write
from xjac.recording.reader import read_log
from xjac.recording.writer import CHUNK_SIZE
from xjac.task.entry import load_task

runner = CliRunner()
SCRIPT = shutil.which("xjac") or str(Path(sys.executable).with_name("xjac"))


def plan_to(tmp_path: Path, task: str = "ex3_2_class4_obstacle.yaml", *extra: str) -> Path:
    out = tmp_path / "run.mcap"
    result = runner.invoke(app, ["plan", str(TASKS / task), "-o", str(out), *extra])
    assert result.exit_code in (0, 3), result.output
    return out


def test_log_has_zstd_chunks_crcs_and_foxglove_topics(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    out = plan_to(tmp_path)
    with open(out, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
        assert {index.compression for index in summary.chunk_indexes} == {"zstd"}
        schemas = {channel.topic: summary.schemas[channel.schema_id].name for channel in summary.channels.values()}
        tf = [json.loads(m.data) for _, c, m in reader.iter_messages(topics=["/tf"])]
        static = [json.loads(m.data) for _, c, m in reader.iter_messages(topics=["/tf_static"])]
        scene = [json.loads(m.data) for _, c, m in reader.iter_messages(topics=["/scene"])]
    assert schemas["/scene"] == "foxglove.SceneUpdate" and schemas["/tf"] == "foxglove.FrameTransforms"
    assert schemas["/tf_static"] == "foxglove.FrameTransforms" and schemas["/log"] == "foxglove.Log"
    assert len(summary.schemas) == len(set(schemas.values()))  # /tf and /tf_static share their schema
    assert [t["child_frame_id"] for t in tf[0]["transforms"]] == ["link1", "link2", "link3"]
    assert len(static) == 1 and [t["child_frame_id"] for t in static[0]["transforms"]] == ["base", "tip"]
    assert [t["parent_frame_id"] for t in static[0]["transforms"]] == ["world", "link3"]
    ids = {entity["id"] for entity in scene[0]["entities"]}
    assert {"link1", "link2", "link3", "tip", "obstacle/post", "reference_path"} <= ids
    [post] = [e for e in scene[0]["entities"] if e["id"] == "obstacle/post"]
    assert post["cylinders"][0]["size"]["x"] == pytest.approx(0.4)  # diameter of the radius-0.2 disk
    data = out.read_bytes()
    assert data.endswith(b"\x89MCAP0\r\n")
    summary_crc = int.from_bytes(data[-12:-8], "little")  # the footer's summary CRC, just before the magic
    assert summary_crc != 0


def close(a: object, b: object, where: str) -> None:
    """Equal, floats to 1e-9 (log times are integer nanoseconds)."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), where
        for key in a:
            close(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), where
        for x, y in zip(a, b, strict=True):
            close(x, y, where)
    elif isinstance(a, float) or isinstance(b, float):
        assert a == pytest.approx(b, rel=1e-9, abs=1e-9), where
    else:
        assert a == b, where


def test_plan_and_analyze_agree_on_every_shared_key(tmp_path: Path) -> None:
    for task in ("ex3_2_class4_obstacle.yaml", "ex3_1_closed_chain.yaml", "four_link_line.yaml"):
        out = tmp_path / f"{task}.mcap"
        planned = runner.invoke(app, ["plan", str(TASKS / task), "-o", str(out), "--json"])
        analyzed = runner.invoke(app, ["analyze", str(out), "--json"])
        assert analyzed.exit_code == planned.exit_code, analyzed.output  # one verdict rule for both
        a, b = json.loads(planned.stdout), json.loads(analyzed.stdout)
        shared = set(a) & set(b) - {"schema_version"}
        assert shared >= {
            "samples",
            "duration",
            "max_tracking_error",
            "max_constraint_residual",
            "singularities",
            "switches",
            "min_clearance",
            "collision",
            "obstacles",
            "status",
            "method",
            "name",
            "min_sigma_min_J",
            "min_sigma_min_Je",
            "max_joint_speed",
        }
        for key in sorted(shared):
            if key in ("max_tracking_error", "max_constraint_residual"):
                assert b[key] < 1e-9 and a[key] < 1e-9
            elif key == "min_sigma_min_Je":
                assert b[key]["time"] == pytest.approx(a[key]["time"]) and b[key]["value"] == pytest.approx(
                    a[key]["value"], abs=1e-9
                )
            else:
                close(a[key], b[key], f"{task}:{key}")


def test_analyze_prints_a_table_and_recomputes_clearance(tmp_path: Path) -> None:
    out = plan_to(tmp_path)
    result = runner.invoke(app, ["analyze", str(out)])
    assert result.exit_code == 0
    assert "obstacle post" in result.stdout and "clear" in result.stdout
    report = json.loads(runner.invoke(app, ["analyze", str(out), "--json"]).stdout)
    assert report["collision"] is False and report["obstacles"][0]["link"] == 3
    assert report["mechanism"] == {"links": [1.0, 1.0, 1.0]}


@pytest.mark.parametrize("fraction", [0.0, 0.001, 0.05, 0.3, 0.5, 0.8, 0.99, 0.9999])
def test_truncated_logs_recover_what_is_complete(tmp_path: Path, fraction: float) -> None:
    data = (SAMPLE_RUNS / "ex3_2_class4_obstacle.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * fraction)])
    result = runner.invoke(app, ["analyze", str(cut), "--json"])
    assert "Traceback" not in result.output
    assert result.exit_code in (3, 4), result.output
    if result.exit_code == 3:
        report = json.loads(result.stdout)
        assert 0 < report["samples"] <= 351 and report["losses"]
        assert report["max_tracking_error"] < 1e-9  # what was recovered is intact
    if fraction >= 0.8:
        assert result.exit_code == 3


def test_random_byte_flips_never_give_a_traceback(tmp_path: Path) -> None:
    data = (SAMPLE_RUNS / "ex3_1_manipulability.mcap").read_bytes()
    rng = random.Random(7)
    seen = set()
    for _ in range(25):
        damaged = bytearray(data)
        for _ in range(rng.choice([1, 1, 3])):
            damaged[rng.randrange(len(damaged))] ^= 1 << rng.randrange(8)
        path = tmp_path / "flip.mcap"
        path.write_bytes(bytes(damaged))
        result = runner.invoke(app, ["analyze", str(path), "--json"])
        assert result.exit_code in (0, 3, 4), result.output
        assert "Traceback" not in result.output
        seen.add(result.exit_code)
    assert 3 in seen  # some flips hit a chunk: its messages are reported lost


def test_not_mcap_and_foreign_logs_are_clear_errors(tmp_path: Path) -> None:
    from mcap.writer import Writer

    text = write(tmp_path, "notes.mcap", "hello, not a log\n")
    result = runner.invoke(app, ["analyze", str(text)])
    assert result.exit_code == 4 and "not an MCAP file" in result.stderr
    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as stream:
        writer = Writer(stream)
        writer.start()
        schema = writer.register_schema("x", "jsonschema", b"{}")
        channel = writer.register_channel("/chatter", "json", schema)
        writer.add_message(channel, 0, b'{"a": 1}', 0)
        writer.finish()
    result = runner.invoke(app, ["analyze", str(foreign)])
    assert result.exit_code == 4 and "not an xjac log" in result.stderr
    assert "Traceback" not in result.output


def _long_task(tmp_path: Path) -> Path:
    """650,000 samples: long enough to interrupt while the log is written. The numpy kernel, so that
    the first run on a fresh clone does not spend its time compiling the numba one instead."""
    text = (TASKS / "ex3_1_manipulability.yaml").read_text().replace("rate: 200", "rate: 200000")
    return write(tmp_path, "long.yaml", text + "  kernel: numpy\n")


def _size(path: Path) -> int:
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return 0


def _partials(folder: Path) -> list[Path]:
    return sorted(folder.glob(".long.mcap.*.partial"))


@pytest.mark.parametrize(
    "sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGKILL], ids=["ctrl-c", "term", "hup", "killed"]
)
def test_an_interrupted_run_leaves_no_final_file_and_keeps_an_existing_one(tmp_path: Path, sig: int) -> None:
    out = tmp_path / "long.mcap"
    out.write_bytes(b"the previous log")
    process = subprocess.Popen(
        [SCRIPT, "plan", str(_long_task(tmp_path)), "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        deadline = time.time() + 60
        while not _partials(tmp_path) and time.time() < deadline and process.poll() is None:
            time.sleep(0.01)
        assert _partials(tmp_path), "the run finished before it could be interrupted"
        [partial] = _partials(tmp_path)
        # the event, not a delay: the log is being written once its first chunk is on disk
        while _size(partial) < CHUNK_SIZE and time.time() < deadline and process.poll() is None:
            time.sleep(0.01)
        assert process.poll() is None, "the run finished before it could be interrupted"
        process.send_signal(sig)
        _, stderr = process.communicate(timeout=60)
    finally:  # never leave the planner running into the next test
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert b"Traceback" not in stderr
    if out.read_bytes() != b"the previous log":
        # the signal came after the log was committed (a loaded machine: the writer outran the
        # wait): never a damaged file, so it must be the whole new log
        assert sig != signal.SIGKILL and not _partials(tmp_path)
        log = read_log(out)
        expected = load_task(_long_task(tmp_path)).problem.sample_count
        assert not log.losses and len(log.messages["/joint_states"]) == expected
        return
    if sig != signal.SIGKILL:  # every signal a process can catch unwinds and removes its partial file
        assert process.returncode == (130 if sig == signal.SIGINT else 128 + sig) and not _partials(tmp_path)
    else:  # a writer that died: its partial file is a damaged log, recovered as far as it goes
        result = runner.invoke(app, ["analyze", str(partial), "--json"])
        assert result.exit_code in (3, 4) and "Traceback" not in result.output


def test_plot_writes_a_png_of_the_expected_size_that_is_not_blank(tmp_path: Path) -> None:
    import matplotlib.image

    png = tmp_path / "run.png"
    result = runner.invoke(app, ["analyze", str(SAMPLE_RUNS / "ex3_2_singular.mcap"), "--plot", str(png)])
    assert result.exit_code == 3, result.output  # the plan in that log stopped at its fold
    image = matplotlib.image.imread(png)
    assert image.shape[:2] == (700, 1400)
    assert image[..., :3].std() > 0.05


def test_ros2_companion_log_is_cdr_only(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = plan_to(tmp_path, "four_link_line.yaml", "--ros2")
    ros2 = tmp_path / "run.ros2.mcap"
    with open(ros2, "rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        messages = [(channel.topic, decoded) for _, channel, _, decoded in reader.iter_decoded_messages()]
        summary = reader.get_summary()
    states = [m for topic, m in messages if topic == "/joint_states"]
    assert len(states) == 351 and list(states[10].name) == ["joint1", "joint2", "joint3", "joint4"]
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    assert out.exists()


def test_no_nan_reaches_a_payload(tmp_path: Path) -> None:
    out = plan_to(tmp_path, "ex3_2_singular.yaml")
    from mcap.reader import make_reader

    with open(out, "rb") as stream:
        for _, _, message in make_reader(stream).iter_messages():
            text = message.data.decode()
            assert "NaN" not in text and "Infinity" not in text
            json.loads(text)
    assert os.path.getsize(out) < 200_000


def _planar_transforms(links: list[float], theta: list[float], ns: int) -> dict[str, object]:
    """/tf of a planar chain written out by hand: base -> link1 -> ... -> linkn, each a turn about z
    at the previous link's length along x."""
    from xjac.recording.schemas import stamp

    out, parent, offset = [], "base", 0.0
    for k, angle in enumerate(theta):
        out.append(
            {
                "timestamp": stamp(ns),
                "parent_frame_id": parent,
                "child_frame_id": f"link{k + 1}",
                "translation": {"x": offset, "y": 0.0, "z": 0.0},
                "rotation": {"x": 0.0, "y": 0.0, "z": math.sin(angle / 2.0), "w": math.cos(angle / 2.0)},
            }
        )
        parent, offset = f"link{k + 1}", float(links[k])
    return {"transforms": out}


def _planar_statics(links: list[float], ns: int) -> dict[str, object]:
    from xjac.recording.schemas import stamp

    frames = [("world", "base", 0.0), (f"link{len(links)}", "tip", float(links[-1]))]
    return {
        "transforms": [
            {
                "timestamp": stamp(ns),
                "parent_frame_id": parent,
                "child_frame_id": child,
                "translation": {"x": offset, "y": 0.0, "z": 0.0},
                "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            }
            for parent, child, offset in frames
        ]
    }


def test_the_streaming_encoder_writes_exactly_what_json_dumps_writes_for_the_payloads() -> None:
    """Every per-sample payload, encoded from the arrays, equals json.dumps of its dict form (the
    form the schemas describe), so the streaming writer changes nothing in the log but its cost."""
    from xjac.recording.schemas import stamp
    from xjac.recording.writer import records
    from xjac.resolve.planner import plan
    from xjac.task.entry import load_task

    problem = load_task(TASKS / "switch_avoid_then_manip.yaml").problem
    run = plan(problem)
    by_topic: dict[str, list[bytes]] = {}
    for _, topic, data in records(run, problem):
        by_topic.setdefault(topic, []).append(data)
    names = [f"joint{i + 1}" for i in range(problem.chain.n)]
    for k in range(run.samples):
        ns = int(round(run.t[k] * 1e9))
        joint = {
            "timestamp": stamp(ns),
            "joints": [
                {"name": name, "position": float(run.theta[k, i]), "velocity": float(run.theta_dot[k, i])}
                for i, name in enumerate(names)
            ],
        }
        state = {
            "timestamp": stamp(ns),
            "tip": run.tip[k].tolist(),
            "target": run.target[k].tolist(),
            "tracking_error": float(run.tracking_error[k]),
            "constraint": run.constraint_names[run.constraint[k]],
            "constraint_residual": float(run.residual[k]),
            "criterion": float(run.criterion[k]),
            "has_criterion": run.has_criterion,
            "sigma_min_J": float(run.sigma_min_J[k]),
            "sigma_min_Je": float(run.sigma_min_Je[k]),
            "det_Je": float(run.det_Je[k]),
        }
        frames = _planar_transforms(problem.chain.links.tolist(), run.theta[k].tolist(), ns)
        for topic, payload in (("/joint_states", joint), ("/xjac/state", state), ("/tf", frames)):
            assert by_topic[topic][k] == json.dumps(payload, separators=(",", ":")).encode(), (topic, k)
    first = int(round(run.t[0] * 1e9))
    static = _planar_statics(problem.chain.links.tolist(), first)
    assert by_topic["/tf_static"] == [json.dumps(static, separators=(",", ":")).encode()]
    times = [t for t, _, _ in records(run, problem)]
    assert times == sorted(times)


def test_the_plot_marks_a_collision_and_draws_the_clearance(tmp_path: Path) -> None:
    """The pseudoinverse run of avoid_class4 collides: its violation is marked (dark orange) in the
    workspace and on the time panels; the clean run has no such mark."""
    import matplotlib.image
    import numpy as np

    png = tmp_path / "pinv.png"
    result = runner.invoke(app, ["analyze", str(SAMPLE_RUNS / "avoid_class4.pinv.mcap"), "--plot", str(png)])
    assert result.exit_code == 3, result.output
    rgb = matplotlib.image.imread(png)[..., :3]
    orange = np.all(np.abs(rgb - np.array([1.0, 140 / 255, 0.0])) < 0.04, axis=-1)
    left, right = orange[:, :700], orange[:, 700:]
    assert left.sum() > 30 and right.sum() > 30  # the marker in the workspace, the lines over time
    clean = tmp_path / "ok.png"
    assert runner.invoke(app, ["analyze", str(SAMPLE_RUNS / "avoid_class4.mcap"), "--plot", str(clean)]).exit_code == 0
    rgb = matplotlib.image.imread(clean)[..., :3]
    assert not np.any(np.all(np.abs(rgb - np.array([1.0, 140 / 255, 0.0])) < 0.04, axis=-1))


@pytest.mark.parametrize(("name", "turn"), [("panda_pose", np.pi / 4), ("tray_level", None), ("panda_circle", 0.0)])
def test_an_oriented_task_s_plot_draws_its_orientation(name: str, turn: float | None) -> None:
    """The orientation panel of analyze --plot, drawn from a real log: the tool's turn from its start
    follows the target's (panda_pose turns 45 deg about the vertical), a planar tip's angle its
    target's, and a held orientation is drawn flat (its round-off not shown as motion)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from xjac.recording.reader import read_log
    from xjac.recording.recorded import TOPICS
    from xjac.reporting.analysis import analyze
    from xjac.reporting.plot import _orientation

    analysis = analyze(read_log(SAMPLE_RUNS / f"{name}.mcap", TOPICS))
    run = analysis.trajectory
    figure, axis = plt.subplots()
    _orientation(axis, analysis.problem.chain, run.t, run.theta, run.target)
    tip, target = (np.asarray(line.get_ydata(), dtype=float) for line in axis.get_lines())
    plt.close(figure)
    np.testing.assert_allclose(tip, target, atol=1e-9)
    if turn is not None:
        assert abs(target[-1] - turn) < 1e-9 and np.all(np.diff(axis.get_ylim()) >= 0.1)
    else:
        assert np.ptp(target) > 0.1  # the tray tilts
