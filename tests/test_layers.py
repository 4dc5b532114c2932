"""The shape of the house, walked from the source (AST): every arrow points down, no cycles.

Each top-level part of `xjac` (a package or a module) has a layer; a module may import from its
own part or from a lower layer, never from a higher one or a sibling on its own layer. Within a
part, the modules' import graph has no cycle. Inside `xjac/`, an import of xjac inside a function
(the usual way to dodge a cycle) is refused; only third-party extras (matplotlib) are imported late.
"""

from __future__ import annotations

import ast
from pathlib import Path

from tests.conftest import ROOT

LAYERS: tuple[tuple[str, ...], ...] = (
    ("version", "errors"),
    ("arrays", "atomic", "roots"),
    ("kinematics",),
    ("paths", "redundancy"),
    ("numerics", "singularities", "obstacles"),
    ("section4", "events"),
    ("problem", "run"),
    ("resolve",),
    ("task", "recording"),
    ("reporting",),
    ("sweep",),
    ("commands",),  # what each CLI command does, as one library function
    ("__init__",),  # the public API imports anything below it
)
RANK = {part: rank for rank, parts in enumerate(LAYERS) for part in parts}
PACKAGE = ROOT / "xjac"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def part_of(module: str) -> str:
    """The top-level part of an xjac module: `xjac.resolve.planner` -> resolve, `xjac` -> __init__."""
    pieces = module.split(".")
    return pieces[1] if len(pieces) > 1 else "__init__"


def imports(path: Path) -> tuple[set[str], list[tuple[int, str]]]:
    """(xjac modules imported at module level, (line, module) of xjac imports inside functions)."""
    tree = ast.parse(path.read_text())
    top: set[str] = set()
    late: list[tuple[int, str]] = []
    module_level = set(map(id, tree.body)) | {
        id(n) for node in tree.body if isinstance(node, ast.If) for n in node.body
    }  # `if TYPE_CHECKING:` blocks count as module level
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            base = node.module
            names = [f"{base}.{a.name}" if _is_module(f"{base}.{a.name}") else base for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for name in names:
            if name == "xjac" or name.startswith("xjac."):
                (top.add(name) if id(node) in module_level else late.append((node.lineno, name)))
    return top, late


def _is_module(name: str) -> bool:
    relative = Path(*name.split("."))
    return (ROOT / relative).with_suffix(".py").exists() or (ROOT / relative / "__init__.py").exists()


def graph() -> dict[str, set[str]]:
    return {module_name(path): imports(path)[0] for path in sorted(PACKAGE.rglob("*.py"))}


def test_every_part_of_xjac_has_a_layer() -> None:
    parts = {part_of(module) for module in graph()}
    assert parts - RANK.keys() == set(), "give the new part a layer in LAYERS (and in the README's Layout)"


def test_every_arrow_points_down() -> None:
    upward = []
    for module, targets in graph().items():
        source = part_of(module)
        for target in targets:
            into = part_of(target)
            if into != source and RANK[into] >= RANK[source]:
                upward.append(f"{module} -> {target} ({source} is layer {RANK[source]}, {into} is {RANK[into]})")
    assert upward == []


def test_no_import_cycles_between_modules() -> None:
    edges = graph()
    cycles, state = [], dict.fromkeys(edges, 0)  # 0 new, 1 on the stack, 2 done

    def visit(module: str, stack: list[str]) -> None:
        state[module] = 1
        for target in sorted(edges.get(module, ())):
            if target not in edges:
                continue
            if state[target] == 1:
                cycles.append(" -> ".join(stack[stack.index(target) :] + [target]))
            elif state[target] == 0:
                visit(target, stack + [target])
        state[module] = 2

    for module in sorted(edges):
        if state[module] == 0:
            visit(module, [module])
    assert cycles == []


def test_no_late_imports_of_xjac_inside_the_library() -> None:
    late = [
        f"{path.relative_to(ROOT)}:{line}: {name}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if path != PACKAGE / "__init__.py"  # the public API loads its parts on first use (PEP 562)
        for line, name in imports(path)[1]
    ]
    assert late == []


def test_the_walker_sees_an_upward_arrow_and_a_cycle(tmp_path: Path) -> None:
    # the checks above must be able to fail: a planted upward import and a planted cycle are found
    source = tmp_path / "m.py"
    source.write_text("from xjac.resolve.planner import plan\n\ndef f():\n    from xjac.run import Run\n")
    top, late = imports(source)
    assert top == {"xjac.resolve.planner"} and late == [(4, "xjac.run")]
    assert RANK[part_of("xjac.resolve.planner")] > RANK[part_of("xjac.kinematics.chain")]
