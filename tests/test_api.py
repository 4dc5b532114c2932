"""The README's Python API example, run as written (the block under "## Python API")."""

from __future__ import annotations

import os
import re

from tests.conftest import ROOT


def test_the_readme_python_example_runs_and_says_what_it_promises(capsys) -> None:  # noqa: ANN001
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python API", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None, "the README's Python API section has no python block"
    cwd = os.getcwd()
    try:
        os.chdir(ROOT)
        exec(compile(code.group(1), "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    printed = capsys.readouterr().out.split()
    assert printed[:2] == ["completed", "True"]  # the example task completes and holds every requirement


def test_the_public_api_is_curated() -> None:
    import xjac

    assert {"load_task", "plan", "analyze", "Run", "Problem"} <= set(xjac.__all__)
    for name in xjac.__all__:
        assert getattr(xjac, name) is not None


def test_the_package_docstring_s_example_runs(monkeypatch) -> None:  # noqa: ANN001
    """Regression: the docstring loaded tasks/three_bar_line.yaml, which does not exist."""
    import textwrap

    import xjac

    code = textwrap.dedent(str(xjac.__doc__).split("stay fast):", 1)[1])
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {}
    exec(compile(code, "xjac.__doc__", "exec"), namespace)  # noqa: S102 (the docs' own example)
    assert namespace["run"].acceptable  # type: ignore[attr-defined]
