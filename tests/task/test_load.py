"""Task files an attacker writes: YAML tags, merge keys, aliases and alias bombs, deep nesting,
huge numbers, control characters, YAML 1.1 surprises, forged error lines, and a fuzz test that
mutates the example tasks at the byte and the YAML-node level. Each is exit 4 with marked lines
(or a plan), never a traceback, and never touches an existing output file."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import TASKS, write
from tests.test_hunt import watchdog

runner = CliRunner()
BASE = (TASKS / "ex3_1_manipulability.yaml").read_text()
LINE = re.compile(r"^.+:\d+:\d+: [^\n]+$")

BOMB = "\n".join(
    ['l0: &l0 ["x","x","x","x","x","x","x","x","x","x"]']
    + [f"l{k}: &l{k} [" + ",".join([f"*l{k - 1}"] * 10) + "]" for k in range(1, 9)]
)


def _with_name(value: str) -> str:
    return re.sub(r"^name: .*$", lambda _: f"name: {value}", BASE, count=1, flags=re.M)


HOSTILE = {
    "python-tag": _with_name("!!python/name:os.system x"),
    "custom-tag": _with_name("!foo bar"),
    "binary": _with_name("!!binary aGVsbG8="),
    "timestamp": _with_name("2026-12-14"),
    "huge-int": _with_name("9" * 5000),
    "nul-escape": _with_name('"a\\0b"'),
    "del": _with_name("a\x7fb"),
    "esc": _with_name('"\\e[31mred"'),
    "bidi": _with_name("abc\u202edef"),
    "newline-forgery": _with_name('"x\\nFAKE.yaml:99:1: forged"'),
    "deep": _with_name("[" * 490 + "]" * 490),
    "recursive-alias": _with_name("&r [*r]"),
    "merge-key": BASE.replace("mechanism:\n", "base: &b {links: [1, 1, 1]}\nmechanism:\n  <<: *b\n", 1),
    "bomb": BOMB + "\n" + BASE,
    "rate-yes": BASE.replace("rate: 200", "rate: yes"),
    "rate-sexagesimal": BASE.replace("rate: 200", "rate: 1:40"),
    "huge-link": BASE.replace("links: [1.0, 1.0, 1.0]", "links: [1e308, 1.0, 1.0]"),
    "link-ratio": BASE.replace("links: [1.0, 1.0, 1.0]", "links: [1e8, 1.0, 1e-3]"),
}


@pytest.mark.parametrize("name", sorted(HOSTILE))
def test_hostile_yaml_is_refused_with_marked_lines_and_nothing_written(tmp_path: Path, name: str) -> None:
    task = write(tmp_path, "hostile.yaml", HOSTILE[name])
    out = tmp_path / "keep.mcap"
    out.write_bytes(b"existing")
    with watchdog(60):
        result = runner.invoke(app, ["plan", str(task), "-o", str(out)])
    assert result.exit_code == 4, result.output
    lines = result.output.strip().splitlines()
    assert lines and all(LINE.match(line) for line in lines), lines
    assert not any("FAKE.yaml" in line and line.startswith("FAKE") for line in lines)
    assert all(ch.isprintable() for line in lines for ch in line), lines
    assert out.read_bytes() == b"existing"


def test_duplicate_obstacle_names_are_refused(tmp_path: Path) -> None:
    text = BASE.replace(
        "mechanism:",
        "obstacles:\n  - {name: post, center: [2.5, 0], radius: 0.1}\n"
        "  - {name: post, center: [0, 2.5], radius: 0.1}\nmechanism:",
        1,
    )
    result = runner.invoke(app, ["check", str(write(tmp_path, "dup.yaml", text))])
    assert result.exit_code == 4 and "obstacles.1.name: duplicate obstacle name 'post'" in result.output


def test_error_lines_come_in_line_order(tmp_path: Path) -> None:
    text = BASE.replace("rate: 200", "rate: -1").replace("links: [1.0, 1.0, 1.0]", "links: [1.0, -1.0, 1.0]")
    text = text.replace("duration: 2.0", "duration: -2.0")
    result = runner.invoke(app, ["check", str(write(tmp_path, "many.yaml", text))])
    numbers = [int(line.split(":")[1]) for line in result.output.strip().splitlines()]
    assert result.exit_code == 4 and len(numbers) >= 2 and numbers == sorted(numbers)


def test_auto_false_without_joints_is_an_error_and_check_prints_what_the_planner_does(tmp_path: Path) -> None:
    text = re.sub(r"  auto: true\n  guess: .*\n", "  auto: false\n", BASE)
    result = runner.invoke(app, ["check", str(write(tmp_path, "auto.yaml", text))])
    assert result.exit_code == 4 and "initial.auto: auto: false needs initial.joints" in result.output
    text = re.sub(r"initial:\n  auto: true\n  guess: .*\n", "", BASE)
    result = runner.invoke(app, ["check", str(write(tmp_path, "none.yaml", text))])
    assert result.exit_code == 0 and yaml.safe_load(result.stdout)["initial"]["auto"] is True


def test_a_task_with_too_many_samples_is_refused_before_planning(tmp_path: Path) -> None:
    text = BASE.replace("rate: 200", "rate: 100000000")
    task = write(tmp_path, "long.yaml", text)
    result = runner.invoke(app, ["plan", str(task), "-o", str(tmp_path / "x.mcap")])
    assert result.exit_code == 4 and "--max-samples" in result.output and not (tmp_path / "x.mcap").exists()
    [line] = result.output.strip().splitlines()
    assert "settings.rate: 325000001 samples" in line and "more than --max-samples 2000000" in line


EXAMPLES = sorted(TASKS.glob("*.yaml"))
scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.floats(-10, 10), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)


def _paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(data, dict):
        for key, value in data.items():
            out += _paths(value, prefix + (key,))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            out += _paths(value, prefix + (i,))
    return out


def _set(data: Any, path: tuple, value: Any) -> Any:
    if not path:
        return value
    data[path[0]] = _set(data[path[0]], path[1:], value)
    return data


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture], derandomize=True)
@given(
    example=st.sampled_from(EXAMPLES),
    node=st.integers(0, 10**6),
    value=scalars,
    flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), max_size=3),
)
def test_mutated_example_tasks_never_break_the_planner(
    tmp_path: Path, example: Path, node: int, value: Any, flips: list[tuple[int, int]]
) -> None:
    data = yaml.safe_load(example.read_text())
    paths = _paths(data)
    data = _set(data, paths[node % len(paths)], value)
    raw = bytearray(yaml.safe_dump(data, sort_keys=False, allow_unicode=True).encode())
    for offset, byte in flips:
        raw[offset % len(raw)] = byte
    task = tmp_path / "mutated.yaml"
    task.write_bytes(bytes(raw))
    out = tmp_path / "keep.mcap"
    out.write_bytes(b"existing")
    with watchdog(120):
        result = runner.invoke(app, ["plan", str(task), "-o", str(out), "--max-samples", "20000"])
    assert "Traceback" not in result.output and "internal error" not in result.output, result.output
    assert result.exit_code in (0, 3, 4), result.output
    if result.exit_code == 4:
        assert out.read_bytes() == b"existing"
        assert all(LINE.match(line) for line in result.output.strip().splitlines()), result.output
