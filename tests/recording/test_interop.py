"""The log format read by an independent implementation: Node's @mcap/core, with every JSON
message validated against its embedded schema and Foxglove's own (@foxglove/schemas) by ajv."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import ROOT, SAMPLE_RUNS, TASKS

INTEROP = ROOT / "tests" / "interop"
NODE_READY = shutil.which("node") is not None and (INTEROP / "node_modules" / "@mcap" / "core").is_dir()
#: .ci/run sets XJAC_REQUIRE_INTEROP=1: there a missing reader fails these tests instead of skipping them
NODE_READY = NODE_READY or os.environ.get("XJAC_REQUIRE_INTEROP") == "1"
#: the Node reader's tests skip, saying why, where `npm ci` has not been run in tests/interop
#: (.ci/run runs it, so CI always runs them)


def validate(*paths: Path) -> tuple[int, list[dict]]:
    node = shutil.which("node")
    assert node, "Node.js is needed for the interop test"
    assert (INTEROP / "node_modules" / "@mcap" / "core").is_dir(), "run `npm ci` in tests/interop first"
    done = subprocess.run(
        [node, "validate.mjs", *map(str, paths)], cwd=INTEROP, capture_output=True, text=True, timeout=300
    )
    assert "Error" not in done.stderr, done.stderr
    return done.returncode, [json.loads(line) for line in done.stdout.splitlines() if line.strip()]


@pytest.mark.interop
@pytest.mark.skipif(not NODE_READY, reason="needs Node.js and `npm ci` in tests/interop (the independent MCAP reader)")
def test_every_sample_run_validates_in_node() -> None:
    code, results = validate(SAMPLE_RUNS)
    assert code == 0, results
    assert len(results) == len(list(SAMPLE_RUNS.glob("*.mcap"))) >= 5
    for result in results:
        assert result["failures"] == []
        assert result["messages"]["/joint_states"] == result["messages"]["/tf"] > 0
        assert result["messages"]["/tf_static"] == 1


@pytest.mark.interop
@pytest.mark.skipif(not NODE_READY, reason="needs Node.js and `npm ci` in tests/interop (the independent MCAP reader)")
def test_a_fresh_log_with_every_kind_of_event_validates(tmp_path: Path) -> None:
    out = tmp_path / "fresh.mcap"
    task = tmp_path / "continue.yaml"
    task.write_text(
        (TASKS / "ex3_2_singular.yaml").read_text().replace("on_singularity: stop", "on_singularity: continue")
    )
    # exit 3: past the fold the nearest other sheet is 7.4 rad away along the self-motion, more than
    # the passage can walk before the path ends, so |G| stays nonzero and the verdict says so
    assert CliRunner().invoke(app, ["plan", str(task), "-o", str(out)]).exit_code == 3
    code, [result] = validate(out)
    assert code == 0 and result["failures"] == []


@pytest.mark.interop
@pytest.mark.skipif(not NODE_READY, reason="needs Node.js and `npm ci` in tests/interop (the independent MCAP reader)")
@pytest.mark.parametrize("name", ["panda_line", "iiwa_arc", "panda_post"])
def test_a_spatial_log_validates_in_node(name: str, tmp_path: Path) -> None:
    """A URDF arm's log: full 3-D transforms, the generated robot description and 3-D scene entities
    pass Foxglove's schemas as Node's reader sees them."""
    out = tmp_path / f"{name}.mcap"
    assert CliRunner().invoke(app, ["plan", str(TASKS / f"{name}.yaml"), "-o", str(out)]).exit_code == 0
    code, [result] = validate(out)
    assert code == 0 and result["failures"] == []
    assert result["messages"]["/joint_states"] == result["messages"]["/tf"] > 100
    assert result["messages"]["/tf_static"] == 1


@pytest.mark.interop
@pytest.mark.skipif(not NODE_READY, reason="needs Node.js and `npm ci` in tests/interop (the independent MCAP reader)")
def test_the_validator_catches_a_message_foxglove_would_reject(tmp_path: Path) -> None:
    # A foxglove.Log message without its required `line`: the check can fail, and does.
    from mcap.writer import Writer

    from xjac.recording.schemas import LOG, schema_bytes

    bad = tmp_path / "bad.mcap"
    with open(bad, "wb") as stream:
        writer = Writer(stream)
        writer.start(library="xjac test")
        channel = writer.register_channel(
            "/log", "json", writer.register_schema("foxglove.Log", "jsonschema", schema_bytes(LOG))
        )
        payload = {"timestamp": {"sec": 0, "nsec": 0}, "level": 2, "message": "m", "name": "n", "file": ""}
        writer.add_message(channel, 0, json.dumps(payload).encode(), 0)
        writer.finish()
    code, [result] = validate(bad)
    assert code == 1
    assert any("line" in failure for failure in result["failures"]), result


@pytest.mark.parametrize("name", ["package.json", "package-lock.json", "validate.mjs"])
def test_the_interop_package_is_committed_with_its_lock_file(name: str) -> None:
    assert (INTEROP / name).is_file()
