"""Every command on both chain kinds, or a refusal the docs repeat (issue 34).

The table in docs/commands.md names every command of the console script; the Section 4 commands
that do not take a URDF arm (sheets: one with more than one spare freedom) refuse one, through the
installed script, with the line the table quotes and exit 4, writing nothing."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest
import yaml

from tests.conftest import ROOT, TASKS

XJAC = shutil.which("xjac")
TABLE = (ROOT / "docs" / "commands.md").read_text().split("### By chain kind", 1)[1].split("###", 1)[0]


def _commands() -> set[str]:
    from cli.main import app

    return {command.name or command.callback.__name__ for command in app.registered_commands}  # type: ignore[union-attr]


def test_the_table_names_every_command() -> None:
    rows = [line.split("|")[1] for line in TABLE.splitlines() if line.startswith("| `")]
    named = {name for row in rows for name in re.findall(r"`(\w+)`", row)}
    assert named == _commands()


@pytest.fixture(scope="module")
def two_constraint_panda(tmp_path_factory: pytest.TempPathFactory) -> Path:
    task = yaml.safe_load((TASKS / "panda_line.yaml").read_text())
    task["mechanism"]["urdf"] = str(TASKS / "robots" / "panda.urdf")
    task["redundancy"]["constraints"]["margin"] = {"optimal": {"criterion": {"joint_limit_margin": {}}}}
    path = tmp_path_factory.mktemp("kinds") / "panda_two.yaml"
    path.write_text(yaml.safe_dump(task))
    return path


@pytest.mark.parametrize(
    ("command", "extra"),
    [
        ("atlas", []),
        ("sheets", ["--at", "0.4,0.2,0.4"]),
        ("meet", ["--constraints", "centred,margin"]),
    ],  # seven joints, m = 3
)
def test_a_section4_command_refuses_a_urdf_task_with_the_documented_line(
    two_constraint_panda: Path, command: str, extra: list[str]
) -> None:
    assert XJAC is not None
    before = set(two_constraint_panda.parent.iterdir())
    done = subprocess.run(
        [XJAC, command, str(two_constraint_panda), *extra],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=two_constraint_panda.parent,
    )
    assert done.returncode == 4 and done.stdout == ""
    line = done.stderr.strip()
    [row] = [r for r in TABLE.splitlines() if r.startswith(f"| `{command}`")]
    quoted = row.split("refused: `", 1)[1].split("`", 1)[0]
    assert "\n" not in line and line.startswith(quoted), (line, quoted)  # sheets: its line goes on with the counts
    assert set(two_constraint_panda.parent.iterdir()) == before


@pytest.mark.parametrize("command", ["atlas", "sheets", "meet"])
def test_the_same_command_takes_a_planar_task(command: str, tmp_path: Path) -> None:
    """The refusal is of the kind, not of the command: a planar task with two constraints runs."""
    assert XJAC is not None
    extra = {
        "atlas": ["--grid", "10", "--json"],  # the kind is what is tested: a coarse grid (60 s at the default)
        "sheets": ["--at", "1.2,1.0", "--json"],
        "meet": ["--constraints", "avoid_post,manip", "--json"],
    }
    task = TASKS / ("switch_avoid_then_manip.yaml" if command != "atlas" else "four_link_atlas.yaml")
    done = subprocess.run(
        [XJAC, command, str(task), *extra[command]], capture_output=True, text=True, timeout=600, cwd=tmp_path
    )
    assert done.returncode in (0, 3), done.stderr
    assert done.stdout.strip().startswith("{")
