"""The README is a contract: every file it names exists, and its two opening commands are the
ones that install and test (the second is what .ci/run runs)."""

from __future__ import annotations

import re

from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()
TOP = ("tasks/", "sample_runs/", "docs/", "tests/", "xjac/", "cli/", "bench/", ".ci/")


def _named_paths(text: str) -> set[str]:
    found = set(re.findall(r"`([A-Za-z0-9_./-]+)`", text)) | set(re.findall(r"\]\(([A-Za-z0-9_./-]+)\)", text))
    return {p for p in found if p.startswith(TOP) and not re.search(r"[*]|[A-Z]{3,}|classN", p)}


def test_every_file_the_readme_names_exists() -> None:
    named = _named_paths(README) | _named_paths((ROOT / "tasks" / "README.md").read_text())
    assert "sample_runs/xjac.foxglove-layout.json" in named
    missing = sorted(p for p in named if not (ROOT / p).exists())
    assert not missing, f"the README names files that do not exist: {missing}"


def test_the_readme_opens_with_the_install_and_the_test_command() -> None:
    blocks = re.findall(r"```bash\n(.*?)```", README, flags=re.S)
    first, second = blocks[0].strip().splitlines()[:2]
    assert "python3 -m venv" in first and "pip install -e ." in first and "xjac plan tasks/" in first
    assert "python3 -m venv" in second and "'.[test]'" in second and second.endswith("python3 -m pytest")
    assert "python3 -m pytest" in (ROOT / ".ci" / "run").read_text()
