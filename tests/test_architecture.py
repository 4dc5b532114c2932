"""The shape of the house (STYLE.md): arrows point down, enforced by ruff's banned-api rule."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys

from tests.conftest import ROOT


def test_ruff_passes_with_the_banned_import_rules() -> None:
    # typer only in cli/, YAML and pydantic only in xjac/task/, mcap only in xjac/recording/.
    ruff = shutil.which("ruff")
    command = [ruff, "check", "."] if ruff else [sys.executable, "-m", "ruff", "check", "."]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_library_never_imports_the_cli() -> None:
    offenders = [
        str(path.relative_to(ROOT))
        for path in (ROOT / "xjac").rglob("*.py")
        if "from cli" in path.read_text() or "import cli" in path.read_text()
    ]
    assert offenders == []


def test_the_cli_is_thin() -> None:
    """Every cli module is under 40 lines, imports no numerics (numpy) and no task, log or planner
    internals: a command parses, calls one xjac.commands function, and prints its Outcome."""
    for path in sorted((ROOT / "cli").glob("*.py")):
        text = path.read_text()
        assert len(text.splitlines()) < 40, f"{path.name}: {len(text.splitlines())} lines"
        assert "import numpy" not in text, path.name
        library = {line.split()[1] for line in text.splitlines() if line.strip().startswith("from xjac.")}
        assert library <= {"xjac.errors", "xjac.version"} | {m for m in library if m.startswith("xjac.commands")}, (
            f"{path.name} reaches past xjac.commands: {sorted(library)}"
        )


KIND_TEST = re.compile(r"isinstance\([^)]*\b(SpatialChain|Chain)\b|planar_only\(")


def _kind_tests() -> dict[str, int]:
    """Per module outside kinematics/, how many times it asks which kind of chain it has."""
    found = {}
    for path in sorted((ROOT / "xjac").rglob("*.py")):
        if path.parent.name == "kinematics":
            continue
        count = sum(
            1 for line in path.read_text().splitlines() if KIND_TEST.search(line) and "def planar_only" not in line
        )
        if count:
            found[str(path.relative_to(ROOT / "xjac"))] = count
    return found


def test_a_chain_kind_test_outside_kinematics_is_the_exception() -> None:
    """The seams (the chain interface, its frame tree, the obstacle protocol) answer what the kinds
    differ in; the kind is asked only where a computation exists for one kind (the compiled kernel's
    choice, the planar closed-form start, Figure 3 on cylinders, the spatial atlas and sheets, the
    task's checks of what a kind accepts). No frame writer asks (recording/: the frame tree), and the
    count only goes down (34 before the frame tree, the obstacle seam and the chain describing itself, 23 after)."""
    found = _kind_tests()
    assert not [module for module in found if module.startswith("recording/")], found
    assert sum(found.values()) <= 23, found
    assert set(found) <= {
        "commands/atlas.py",
        "commands/sheets.py",
        "numerics/compiled.py",
        "obstacles/spatial_classes.py",
        "redundancy/link_line.py",
        "reporting/atlas_report.py",
        "resolve/branch/start.py",
        "task/steps.py",
    }, found
