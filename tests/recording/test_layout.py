"""layout.py: every topic and message path a generated layout names exists in a log of that chain."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.conftest import SAMPLE_RUNS, json_messages
from xjac.recording.layout import layout, named_paths


@pytest.mark.parametrize("name", ["ex3_2_singular", "four_link_line", "two_posts_circle"])
def test_every_named_topic_and_path_exists_in_a_log_of_that_chain(name: str) -> None:
    messages = json_messages(SAMPLE_RUNS / f"{name}.mcap")
    n = len(messages["/joint_states"][0]["joints"])
    topics, paths = named_paths(layout(n))
    assert topics <= set(messages), topics - set(messages)
    for topic, field, index, item in paths:
        sample = messages[topic][0]
        assert field in sample, (topic, field)
        if index is not None:
            assert index < len(sample[field]), (topic, field, index)
            if item is not None:
                assert item in sample[field][index], (topic, field, index, item)
    # a three-link layout names no fourth joint, and the 3D panel uses the current key
    assert all(index is None or index < n for _, _, index, _ in paths)
    assert any(item == "position" for _, _, _, item in paths)  # joint angles plotted from foxglove.JointStates
    assert "axisSize" in json.dumps(layout(n)) and "axisScale" not in json.dumps(layout(n))


def test_the_robot_description_is_the_urdf_of_the_chain() -> None:
    messages = json_messages(SAMPLE_RUNS / "four_link_line.mcap")
    [description] = messages["/robot_description"]
    assert description["data"].count('type="continuous"') == 4


def test_the_shipped_layout_is_the_generated_one_and_the_command_writes_it(tmp_path: Path) -> None:
    shipped = json.loads((SAMPLE_RUNS / "xjac.foxglove-layout.json").read_text())
    assert shipped == layout(3)
    xjac = shutil.which("xjac")
    assert xjac
    out = tmp_path / "layout.json"
    done = subprocess.run(
        [xjac, "layout", str(SAMPLE_RUNS / "four_link_line.mcap"), "-o", str(out)], capture_output=True, text=True
    )
    assert done.returncode == 0 and json.loads(out.read_text()) == layout(4)
