"""mypy (configured in pyproject.toml) finds no error in xjac/ and cli/."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import ROOT


def test_mypy_is_clean() -> None:
    done = subprocess.run([sys.executable, "-m", "mypy"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_package_ships_its_py_typed_marker() -> None:
    assert (ROOT / "xjac" / "py.typed").is_file()
