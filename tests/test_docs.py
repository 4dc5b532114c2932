"""The docs site builds in mkdocs' strict mode: a broken link, a missing picture or a page left out
of the nav fails the suite (and the check is shown to fail on each). The README stays a door."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

pytest.importorskip("mkdocs")


def build(root: Path, site: Path) -> subprocess.CompletedProcess[str]:
    environment = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(root / "mkdocs.yml"), "-d", str(site)],
        capture_output=True,
        text=True,
        timeout=300,
        env=environment,
    )


def copy_of_the_docs(tmp_path: Path) -> Path:
    root = tmp_path / "repo"
    shutil.copytree(ROOT / "docs", root / "docs")
    shutil.copy(ROOT / "mkdocs.yml", root / "mkdocs.yml")
    (root / "tasks").mkdir()
    shutil.copy(ROOT / "tasks" / "README.md", root / "tasks" / "README.md")
    shutil.copytree(ROOT / "sample_runs", root / "sample_runs", ignore=shutil.ignore_patterns("*.mcap"))
    return root


def test_the_site_builds_in_strict_mode(tmp_path: Path) -> None:
    done = build(ROOT, tmp_path / "site")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "site" / "spatial" / "index.html").is_file()
    assert (tmp_path / "site" / "task-format" / "index.html").is_file()
    assert (tmp_path / "site" / "images" / "tray_level.png").is_file()


@pytest.mark.parametrize("damage", ["broken link", "missing picture", "page out of the nav"])
def test_the_strict_build_fails_on_damage(tmp_path: Path, damage: str) -> None:
    root = copy_of_the_docs(tmp_path)
    assert build(root, tmp_path / "site0").returncode == 0  # the copy builds as the original does
    page = root / "docs" / "planner.md"
    if damage == "broken link":
        page.write_text(page.read_text() + "\nSee [nowhere](no_such_page.md).\n")
    elif damage == "missing picture":
        page.write_text(page.read_text() + "\n![gone](images/no_such_picture.png)\n")
    else:
        (root / "docs" / "orphan.md").write_text("# Orphan\n")
    done = build(root, tmp_path / "site1")
    assert done.returncode != 0, done.stderr


def test_the_readme_is_a_door_not_a_room() -> None:
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 150
    assert len(text.split()) <= 1500
    prose = [p for p in text.split("\n\n") if not p.lstrip().startswith(("|", "```", "-"))]
    assert max(len(paragraph.split()) for paragraph in prose) <= 200
