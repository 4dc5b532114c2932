"""The planar and spatial numba kernels share their drivers by copy (numba's on-disk cache keys a
compiled function by its module, so one driver cannot call either kernel's `_system`): the copies'
syntax trees must be the same, up to what the kinds differ in (the task's rows m, the work arrays'
layout), so a fix to one driver cannot miss the other (STYLE.md: kernels written once)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests.conftest import ROOT

NUMERICS = ROOT / "xjac" / "numerics"
#: the drivers both kernels carry: the corrector, the per-sample diagnostics, the verdict's measures
SHARED = ["correct", "_correct_range", "diagnose", "_diagnose_range", "check"]


class _Normalize(ast.NodeTransformer):
    """What the two kinds may differ in, made the same: `m` (the planar kernel's task has two
    rows), `_work`'s arguments, and which slots of the work tuple a driver unpacks."""

    def visit_Name(self, node: ast.Name) -> ast.AST:
        return ast.Constant(2) if node.id == "m" else node

    def visit_Call(self, node: ast.Call) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.func, ast.Name) and node.func.id == "_work":
            node.args = node.args[:1]
        return node

    def visit_Subscript(self, node: ast.Subscript) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.value, ast.Name) and node.value.id == "work":
            node.slice = ast.Constant("slot")
        return node


def _body(path: Path, name: str) -> str:
    tree = ast.parse(path.read_text())
    function = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == name)
    statements = [
        s
        for s in function.body
        if not (isinstance(s, ast.Expr) and isinstance(s.value, ast.Constant))  # the docstring
        and not (isinstance(s, ast.Assign) and [ast.unparse(t) for t in s.targets] == ["m"])  # m = _task_rows(...)
    ]
    normalized = [_Normalize().visit(s) for s in statements]
    return "\n".join(ast.dump(s) for s in normalized)


@pytest.mark.parametrize("name", SHARED)
def test_the_planar_and_spatial_kernels_drive_their_systems_alike(name: str) -> None:
    planar, spatial = _body(NUMERICS / "kernel.py", name), _body(NUMERICS / "spatial_kernel.py", name)
    assert planar == spatial, f"{name}: the two kernels' copies differ"


def test_the_comparison_sees_a_changed_copy(tmp_path: Path) -> None:
    """A one-token change in one copy (the step cap 0.5 -> 0.25) is seen."""
    changed = tmp_path / "kernel.py"
    source = (NUMERICS / "kernel.py").read_text()
    assert source.count("0.5 / max(") == 1
    changed.write_text(source.replace("0.5 / max(", "0.25 / max("))
    assert _body(changed, "_correct_range") != _body(NUMERICS / "spatial_kernel.py", "_correct_range")
    assert _body(NUMERICS / "kernel.py", "_correct_range") == _body(NUMERICS / "spatial_kernel.py", "_correct_range")
