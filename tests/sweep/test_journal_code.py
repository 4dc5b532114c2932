"""A journal is bound to xjac's code, not only its version string (issue 35): a journal written by
another build of the same version is not trusted."""

from __future__ import annotations

import shutil
from pathlib import Path

from xjac.sweep.journal import PACKAGE, code_digest


def test_the_code_digest_changes_with_any_source_byte_and_only_then(tmp_path: Path) -> None:
    package = PACKAGE
    copy = tmp_path / "xjac"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = code_digest.__wrapped__(copy)
    assert before == code_digest.__wrapped__(copy)  # a function of the files alone
    assert before == code_digest()  # the installed package is these files
    target = copy / "resolve" / "checks" / "verdict.py"
    target.write_bytes(target.read_bytes() + b"\n# another build\n")
    assert code_digest.__wrapped__(copy) != before
