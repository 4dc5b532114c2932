"""Compile the kernels into numba's cache once: `python -m xjac.commands.warm [planar|spatial]`.

On a fresh machine (an empty numba cache) the planar kernel compiles in about 75 s and the
spatial one in about 110 s, one core each (measured on the bench machine); a plan that takes the
compiled backend first pays that once and says so on a terminal. Without an argument both are
compiled side by side, each in its own process. The test suite runs this before its workers
start (tests/conftest.py), so that two workers never compile the same kernel at once and no test's
time is a compile's. Where the cache is already warm it costs a process start and a load (about
2 s). Without numba it does nothing and exits 0. Bounded: each compile is a fixed set of
functions; a process that runs past LIMIT seconds is stopped and the next plan compiles what is
missing itself.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from xjac.resolve.planner import plan
from xjac.task.entry import load_task

#: the longest a compile may take before it is given up (seconds; the slowest measured is 110 s)
LIMIT = 900.0

_PLANAR = """
mechanism: {links: [1.0, 0.8, 0.6]}
path:
  start: [1.6, 0.4]
  segments: [{line: {to: [1.0, 1.2]}, duration: 1.0}, {hold: {}, duration: 0.2}]
initial: {auto: true}
redundancy: {constraints: {c: {optimal: {criterion: {sin2: {}}, goal: maximize}}}}
settings: {rate: 20, kernel: compiled}
"""

_SPATIAL_URDF = """<robot name="warm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0 0 0.3"/>
    <axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""

_SPATIAL = """
mechanism: {urdf: warm.urdf, tip: l4}
path:
  frame: position
  segments: [{line: {to: [0.3, 0.1, 0.6]}, duration: 1.0}, {hold: {}, duration: 0.2}]
initial: {joints: [0.1, 0.5, 0.8, 0.2]}
redundancy: {constraints: {c: {optimal: {criterion: {joint_centering: {}}, goal: minimize}}}}
settings: {rate: 20, kernel: compiled}
"""


def _compile(kind: str) -> None:
    """Plan a small task of this kind with the compiled kernel: every entry point a plan calls is
    compiled (or loaded) with the types plans give it (the hold: samples diagnosed after the
    trace, as every path with a hold or a passage has them)."""
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        (root / "warm.urdf").write_text(_SPATIAL_URDF)
        (root / "task.yaml").write_text(_PLANAR if kind == "planar" else _SPATIAL)
        plan(load_task(root / "task.yaml").problem)


def main(argv: list[str]) -> int:
    try:
        import numba  # noqa: F401
    except ImportError:
        return 0
    if argv and argv[0] in ("planar", "spatial"):
        _compile(argv[0])
        return 0
    if argv:
        print("usage: python -m xjac.commands.warm [planar|spatial]", file=sys.stderr)
        return 2
    workers = [subprocess.Popen([sys.executable, "-m", "xjac.commands.warm", kind]) for kind in ("planar", "spatial")]
    codes = []
    for worker in workers:
        try:
            codes.append(worker.wait(timeout=LIMIT))
        except subprocess.TimeoutExpired:
            worker.kill()
            worker.wait()
            codes.append(1)
    return max(codes)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
