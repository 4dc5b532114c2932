"""Shared helpers: chains, hypothesis strategies for configurations, central differences."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import strategies as st

from xjac.kinematics.chain import Chain

ROOT = Path(__file__).resolve().parent.parent
TASKS = ROOT / "tasks"
SAMPLE_RUNS = ROOT / "sample_runs"

UNIT3 = Chain(np.ones(3))

#: The suite's depth. By default each property family draws a few well-chosen examples (its found
#: cases kept as @example) so the whole suite fits 20 minutes on a loaded 2-core machine (issue 35);
#: `XJAC_TEST_DEPTH=deep python3 -m pytest` draws each family's full count, for a local run before
#: a release. Counts, never seconds: no test depends on how fast the machine is.
DEEP = os.environ.get("XJAC_TEST_DEPTH", "") == "deep"


def examples(quick: int, deep: int) -> int:
    """How many examples (or laps, or random tasks) a family draws: `quick` by default, `deep` with
    XJAC_TEST_DEPTH=deep."""
    return deep if DEEP else quick


CHAINS = [
    UNIT3,
    Chain(np.array([1.0, 0.7, 0.4])),
    Chain(np.array([1.0, 0.8, 0.6, 0.4])),
    Chain(np.array([0.5, 1.2, 0.9, 0.7, 0.3])),
]

angle = st.floats(-np.pi, np.pi, allow_nan=False, allow_infinity=False)
#: a planar chain's link lengths, a point of its plane and a seed for its configurations: what the
#: clearance tests of both chain kinds draw
link_lengths = st.lists(st.floats(0.2, 2.0), min_size=2, max_size=6)
plane_points = st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
seeds = st.integers(0, 2**32 - 1)


def configurations(n: int, count: int = 1) -> st.SearchStrategy[np.ndarray]:
    """Random joint arrays of shape (count, n); singular ones are mixed in on purpose."""
    random = st.lists(angle, min_size=n * count, max_size=n * count).map(lambda v: np.array(v).reshape(count, n))
    special = st.sampled_from([0.0, np.pi, -np.pi, 2 * np.pi / 3, 1e-9])
    near_singular = st.tuples(angle, *([special] * (n - 1))).map(lambda v: np.tile(np.array(v), (count, 1)))
    return st.one_of(random, random, near_singular)


def central_difference(f: Callable[[np.ndarray], np.ndarray], theta: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """d f / d theta by central differences; the new axis is last: (..., out..., n)."""
    n = theta.shape[-1]
    columns = []
    for k in range(n):
        step = np.zeros(n)
        step[k] = h
        columns.append((f(theta + step) - f(theta - step)) / (2 * h))
    return np.stack(columns, axis=-1)


def assert_criterion_derivatives(
    criterion, chain: Chain, theta: np.ndarray, rtol: float, atol_gradient: float, atol_hessian: float
) -> None:  # noqa: ANN001
    """A criterion's analytic gradient and Hessian against central differences of its value and gradient."""
    from xjac.kinematics.cache import Kinematics

    kin = Kinematics(chain, theta)
    numeric = central_difference(lambda t: criterion.value(Kinematics(chain, t)), theta)
    np.testing.assert_allclose(
        criterion.gradient(kin), numeric, rtol=rtol, atol=atol_gradient, err_msg=type(criterion).__name__
    )
    numeric = central_difference(lambda t: criterion.gradient(Kinematics(chain, t)), theta)
    np.testing.assert_allclose(
        criterion.hessian(kin), numeric, rtol=rtol, atol=atol_hessian, err_msg=type(criterion).__name__
    )


def json_messages(log: Path) -> dict[str, list[dict]]:
    """Every message of a JSON log by topic, read by the mcap library with CRCs checked (not by xjac)."""
    import json

    from mcap.reader import make_reader

    out: dict[str, list[dict]] = {}
    with open(log, "rb") as stream:
        for _, channel, message in make_reader(stream, validate_crcs=True).iter_messages():
            out.setdefault(channel.topic, []).append(json.loads(message.data))
    return out


#: the installed console script (next to this interpreter when the venv's bin is not on PATH)
SCRIPT = shutil.which("xjac") or str(Path(sys.executable).with_name("xjac"))


def run_xjac(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """`xjac ARGS...` through the installed console script, as a shell runs it (text output)."""
    return subprocess.run([SCRIPT, *args], capture_output=True, text=True, timeout=timeout)


def write(tmp_path: Path, name: str, text: str) -> Path:
    """A real YAML file in the test's folder."""
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture
def unit3() -> Chain:
    return UNIT3


def frame_z(axis: np.ndarray) -> np.ndarray:
    """A rotation whose z column is the unit `axis` (how coal and Foxglove place a cylinder or capsule)."""
    z = axis / np.linalg.norm(axis)
    x = np.cross(z, [1.0, 0.0, 0.0])
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def pytest_configure(config: pytest.Config) -> None:
    """Before any worker starts (the controller, or the one process of -n 0): compile xjac's
    kernels into numba's cache once, planar and spatial side by side (xjac/commands/warm.py), so
    that two workers never compile the same kernel at once and no test's time is a compile. About
    90-130 s on a fresh cache, 2 s on a warm one."""
    if hasattr(config, "workerinput"):  # an xdist worker: the controller has warmed the cache
        return
    begin = time.monotonic()
    subprocess.run([sys.executable, "-m", "xjac.commands.warm"], check=False)
    spent = time.monotonic() - begin
    if spent > 10.0:
        sys.stderr.write(f"xjac's kernels compiled into numba's cache in {spent:.0f} s (once)\n")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """The slow families first (a stable sort: the order within each group is kept), so that on
    several workers (pytest-xdist) the run ends on short tests rather than waiting for a long one
    begun last."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
