"""mkdocs hook: pages and pictures that live elsewhere in the repository join the site as if they
were in docs/, so strict mode checks every link to them. The task format's one source is
tasks/README.md (the site's task-format.md); pictures of sample runs stay in sample_runs/ (the
site's images/)."""

from __future__ import annotations

from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig
from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]
PICTURES = (".png", ".gif")


def on_files(files: Files, config: MkDocsConfig) -> Files:
    files.append(File.generated(config, "task-format.md", abs_src_path=str(ROOT / "tasks" / "README.md")))
    for picture in sorted((ROOT / "sample_runs").iterdir()):
        if picture.suffix in PICTURES:
            files.append(File.generated(config, f"images/{picture.name}", abs_src_path=str(picture)))
    return files
