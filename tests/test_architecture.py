"""The shape of the house (STYLE.md): arrows point down, enforced by ruff's banned-api rule."""

from __future__ import annotations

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
