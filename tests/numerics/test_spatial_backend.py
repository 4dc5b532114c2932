"""The compiled backend for URDF arms (numerics/spatial_kernel.py) against the numpy backend on
random spatial chains with one redundant freedom (revolute and prismatic joints, a position task
with 4 joints or a pose task with 7), random constraints and configurations (singular ones
included): the same F, J_e, diagnostics and verdict measures; and the same plans of the shipped
pose tasks. Pinocchio checks the numpy backend's kinematics elsewhere (tests/kinematics)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import xjac
from tests.conftest import TASKS, examples
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.spatial import SpatialChain, rotation, rotation_matrix
from xjac.numerics import kernel, spatial_kernel
from xjac.numerics.backend import backend_for
from xjac.numerics.compiled import AUTO_SAMPLES, AUTO_SPATIAL_HEAVY, AUTO_SPATIAL_LIGHT, Compiled, auto_samples
from xjac.numerics.numpy_backend import NumpyBackend
from xjac.redundancy.constraints import JointEquality, JointHeld, Optimal
from xjac.redundancy.criteria import (
    CORES,
    JointCentering,
    JointLimitMargin,
    Manipulability,
    ObstacleClearance,
    Sin2,
    WeightedSum,
)

pytestmark = pytest.mark.skipif(not kernel.available(), reason="numba (the fast extra) is not installed")


@st.composite
def chains(draw: st.DrawFn, frame: str | None = None, spare: int | None = None) -> SpatialChain:
    """A random serial chain with n = m + r joints (r spare freedoms: 1 to 3 for a position task,
    1 or 2 for a pose or a tool axis; `spare` fixes r): random origins (offsets, rotations), unit
    axes, some joints prismatic, a random tip offset; a tool axis gets a random axis and chart."""
    frame = frame or draw(st.sampled_from(["position", "pose", "axis"]))
    r = spare or draw(st.integers(1, 3 if frame == "position" else 2))
    n = {"position": 3, "pose": 6, "axis": 5}[frame] + r
    unit = st.lists(st.floats(-1, 1), min_size=3, max_size=3).map(np.array).filter(lambda v: np.linalg.norm(v) > 0.2)
    origins = np.tile(np.eye(4), (n, 1, 1))
    for k in range(n):
        axis = draw(unit)
        origins[k, :3, :3] = rotation(axis / np.linalg.norm(axis), np.array(draw(st.floats(-math.pi, math.pi))))
        origins[k, :3, 3] = draw(st.lists(st.floats(-0.4, 0.4), min_size=3, max_size=3))
    axes = np.array([draw(unit) for _ in range(n)])
    prismatic = tuple(draw(st.booleans()) and draw(st.booleans()) for _ in range(n))
    tip = np.eye(4)
    tip[:3, 3] = draw(st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3))
    if frame != "axis":
        return SpatialChain(origins, axes, prismatic, tip, frame=frame)
    pole = draw(unit)
    chart = rotation(pole / np.linalg.norm(pole), np.array(draw(st.floats(-math.pi, math.pi))))
    return SpatialChain(origins, axes, prismatic, tip, frame="axis", tool_axis=draw(unit), chart=chart)


def clearances(n: int) -> st.SearchStrategy[ObstacleClearance]:
    """obstacle_clearance of a random sphere, cylinder or capsule core (`a`, `b` in a 2 m box)
    from a random set of links, with 2 to 8 Gauss nodes a link."""
    point = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).map(np.array)
    links = st.lists(st.integers(1, n), min_size=1, max_size=n, unique=True).map(lambda k: tuple(sorted(k)))
    return st.builds(
        ObstacleClearance,
        st.sampled_from(CORES),
        point,
        point.filter(lambda b: float(np.linalg.norm(b)) > 0.2),
        links,
        st.integers(2, 8),
    )


def constraints(n: int, one_row: bool = True, revolute: bool = False) -> st.SearchStrategy[object]:
    vector = st.lists(st.floats(-1.5, 1.5), min_size=n, max_size=n).map(np.array)
    width = st.lists(st.floats(0.2, 3.0), min_size=n, max_size=n).map(np.array)
    simple = st.one_of(
        st.builds(JointCentering, vector, width),
        st.just(JointLimitMargin(np.full(n, -3.5), np.full(n, 3.5))),
        st.lists(st.booleans(), min_size=n, max_size=n).map(  # some joints without limits (continuous)
            lambda free: JointLimitMargin(np.where(free, -np.inf, -3.5), np.where(free, np.inf, 3.5))
        ),
        st.just(Manipulability()),
        *([clearances(n)] if revolute else []),  # the clearance criterion is for revolute chains
    )
    criterion = st.one_of(
        simple,
        st.lists(st.tuples(st.floats(0.1, 2.0), simple), min_size=1, max_size=3).map(lambda t: WeightedSum(tuple(t))),
    )
    pair = st.lists(st.integers(1, n), min_size=2, max_size=2, unique=True).map(tuple)
    optimal = st.builds(Optimal, criterion, st.sampled_from(["maximize", "minimize"]))
    if not one_row:  # more than one spare freedom: a one-row constraint would leave J_e not square
        return optimal
    return st.one_of(
        optimal,
        st.builds(JointEquality, pair),
        st.builds(JointHeld, st.integers(1, n), st.floats(-2, 2)),
    )


@st.composite
def cases(draw: st.DrawFn) -> tuple[SpatialChain, object, np.ndarray]:
    chain = draw(chains())
    theta = np.array(
        draw(st.lists(st.lists(st.floats(-3, 3), min_size=chain.n, max_size=chain.n), min_size=1, max_size=4))
    )
    if draw(st.booleans()):  # a joint at 0 and its neighbours lined up: singular configurations too
        theta[0, : chain.n // 2] = 0.0
    return chain, draw(constraints(chain.n, chain.redundancy == 1, not any(chain.prismatic))), theta


def _moved(T: np.ndarray, offset: list[float]) -> np.ndarray:
    T = T.copy()
    T[:3, 3] = offset
    return T


def _turned(angle: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation(np.array([0.0, 0.0, 1.0]), np.array(angle))
    return T


def _turned_y(angle: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = rotation(np.array([0.0, 1.0, 0.0]), np.array(angle))
    return T


def _close(a: np.ndarray, b: np.ndarray, scale: float = 1.0) -> None:
    assert np.all(np.isfinite(a)) and a.shape == b.shape
    assert np.max(np.abs(a - b), initial=0.0) <= 1e-9 * max(scale, float(np.max(np.abs(b), initial=0.0)), 1.0)


@settings(max_examples=examples(40, 120), deadline=None)
@given(cases())
@example(  # two nearly parallel axes (cond(J) about 1e4): J_e's G row 2e-9 apart, by round-off alone
    (
        SpatialChain(
            np.stack([np.eye(4), _moved(np.eye(4), [0, 0, 0.03125]), np.eye(4), _moved(_turned(1.0), [0, 0.25, 0])]),
            np.array([[0.0, 0.4472136, 0.89442719], [0.0, 1.0, 0.0], [0.0, 0.99996948, 0.00781226], [1.0, 0.0, 0.0]]),
            (False, False, False, False),
            _moved(np.eye(4), [0, 0.25, 0]),
            frame="position",
        ),
        Optimal(JointCentering(np.array([0.0, 0.0, 0.0, 1.0]), np.ones(4)), "maximize"),
        np.zeros((1, 4)),
    )
)
@example(  # the Panda's own kinematics, straight arm (a kinematic singularity of the pose task)
    (
        xjac.load_task(TASKS / "panda_pose.yaml").chain,
        Optimal(JointCentering(np.zeros(7), np.ones(7))),
        np.zeros((1, 7)),
    )
)
@example(  # two prismatic joints along the tip's axis: manipulability moves with no configuration,
    # its row scale was round-off (1.4e-16) and G / scale O(1) noise, 0.04 against -0.06 (drawn in a run)
    (
        SpatialChain(
            np.stack([np.eye(4), _turned_y(1.0), np.eye(4), np.eye(4)]),
            np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]]),
            (False, True, True, False),
            _moved(np.eye(4), [0, 0, 0.25]),
            frame="position",
        ),
        Optimal(Manipulability(), "maximize"),
        np.zeros((1, 4)),
    )
)
@example(  # figure1_cylinder at its sample 139: J[0, 0] is exactly -0.0, and the null basis's sign
    # rule read it as positive (alpha from copysign is not): the compiled N, G row and det J_e flipped
    # mid-plan, a crossing numpy does not see
    (
        xjac.load_task(TASKS / "figure1_cylinder.yaml").chain,
        xjac.load_task(TASKS / "figure1_cylinder.yaml").constraint,
        np.array([[0.0, -0.9881784694858203, 2.649668773940455, -1.0307226815912278]]),
    )
)
def test_the_spatial_kernel_matches_the_numpy_backend(case: tuple[SpatialChain, object, np.ndarray]) -> None:
    chain, constraint, theta = case
    compiled, numpy = backend_for(chain, constraint, "compiled", 1), backend_for(chain, constraint, "numpy", 1)  # type: ignore[arg-type]
    assert isinstance(compiled, Compiled) and isinstance(numpy, NumpyBackend)
    m = chain.m
    target = np.tile(chain.task_value(np.full(chain.n, 0.3)), (len(theta), 1))
    velocity = np.tile(np.linspace(-0.2, 0.3, m), (len(theta), 1))
    # where J loses rank the null vector is decided by round-off in either backend, and near it the
    # Lagrange multipliers (J J^T)^-1 J grad g carry round-off times cond(J)^2 (a condition number of
    # 1e4 gave J_e's entries apart by 2e-9 relative): there both must be finite, and equal to 1e-9
    # only where cond(J) < 1e3
    singular_values = np.linalg.svd(Kinematics(chain, theta).J, compute_uv=False)
    defined = singular_values[:, -1] > 1e-3 * singular_values[:, 0]
    for k in range(len(theta)):
        F_c, J_c = compiled.system(theta[k], target[k])
        F_n, J_n = numpy.system(theta[k], target[k])
        assert np.all(np.isfinite(F_c)) and np.all(np.isfinite(J_c))
        if defined[k]:
            _close(F_c, F_n)
            _close(J_c, J_n)
    theta, target, velocity = theta[defined], target[defined], velocity[defined]
    if len(theta) == 0:
        return
    ours, theirs = compiled.diagnose(theta, target, velocity), numpy.diagnose(theta, target, velocity)
    regular = np.abs(theirs.det_Je) > 1e-6  # theta' = J_e^-1 [x'; 0] is only stable away from det = 0
    for name, a, b in zip(ours._fields, ours, theirs, strict=True):
        if name == "theta_dot":
            _close(a[regular], b[regular], float(np.max(np.abs(b), initial=1.0)))
        elif name in ("sigma_min_J", "sigma_min_Je"):  # from the Gram matrix (eps |J|^2 / sigma) or an SVD
            assert np.all(np.abs(a - b) <= 1e-10 * max(1.0, float(np.max(b)))), (name, a, b)
        else:
            _close(a, b)
    for a, b in zip(compiled.check(theta, target), numpy.check(theta, target), strict=True):
        _close(a, b)
    knots = np.array([0.0, 0.4, 1.0])
    line = theta[0] + knots[:, None]
    _close(
        compiled.predict(knots, line, np.ones((3, chain.n)), np.zeros(3, dtype=bool), np.array([0.7])),
        theta[0][None] + 0.7,
    )


def test_what_the_spatial_kernel_does_not_know_takes_the_numpy_backend() -> None:
    panda = xjac.load_task(TASKS / "panda_pose.yaml").chain
    position = xjac.load_task(TASKS / "panda_line.yaml").chain  # 7 joints, m = 3: four freedoms
    assert spatial_kernel.encode(Optimal(Sin2()), panda) is None
    assert spatial_kernel.encode(JointHeld(7, 0.5), position) is None  # one row for four spare freedoms
    assert spatial_kernel.encode(JointEquality((1, 2)), position) is None
    assert isinstance(backend_for(position, Optimal(Sin2()), "compiled", 1), NumpyBackend)
    centering = Optimal(JointCentering(np.zeros(7), np.ones(7)))
    assert isinstance(backend_for(position, centering, "compiled", 1), Compiled)  # four spare freedoms
    assert isinstance(backend_for(panda, centering, "compiled", 1), Compiled)
    slider = SpatialChain(
        np.tile(np.eye(4), (4, 1, 1)), np.eye(3)[[0, 1, 2, 0]], (False, True, False, False), np.eye(4)
    )
    ball = ObstacleClearance("point", np.ones(3), np.zeros(3), (1, 2))
    assert spatial_kernel.encode(Optimal(ball), slider) is None  # the clearance criterion is for revolute chains
    assert spatial_kernel.encode(Optimal(ball), panda) is not None


@pytest.mark.parametrize(
    "task", ["panda_post.yaml", "figure1_cylinder.yaml", "figure1_pose.yaml", "ur5_drill.yaml", "ur5_fold.yaml"]
)
def test_compiled_and_numpy_plan_the_clearance_and_tool_axis_tasks_alike(task: str) -> None:
    """obstacle_clearance on URDF arms (a capsule post beside manipulability and centering; the
    Figure 1 arm's cylinder, position and pose tasks) and the UR5's tool-axis tasks (m = 5, one of
    them stopping at its wrist singularity): the compiled kernel gives numpy's plan."""
    problem = xjac.load_task(TASKS / task)
    assert isinstance(backend_for(problem.chain, problem.constraint, "compiled", 1), Compiled)
    _both_ways(problem)


def _both_ways(problem: xjac.Problem) -> tuple[xjac.Run, xjac.Run]:
    """The problem planned with the compiled kernel and with numpy: the same plan, sample by sample
    (status, events and their times, violations, joints and |G|)."""
    a, b = (xjac.plan(replace(problem, settings=replace(problem.settings, kernel=k))) for k in ("compiled", "numpy"))
    assert a.status == b.status and a.samples == b.samples
    assert [type(e).__name__ for e in a.events] == [type(e).__name__ for e in b.events]
    assert all(abs(x.time - y.time) < 1e-7 for x, y in zip(a.events, b.events, strict=True))
    assert [v.kind for v in a.violations] == [v.kind for v in b.violations]
    assert np.max(np.abs(a.theta - b.theta)) < 1e-9
    assert np.max(np.abs(a.residual - b.residual)) < 1e-9
    return a, b


PANDA_CONSTRAINTS = {
    "centering": None,  # the task's own
    "limits": Optimal(JointLimitMargin(np.full(7, -2.9), np.full(7, 2.9)), "maximize"),
    "sum": Optimal(
        WeightedSum(
            ((1.0, JointCentering(np.zeros(7), np.ones(7))), (0.1, JointLimitMargin(np.full(7, -2.9), np.full(7, 2.9))))
        ),
        "minimize",
    ),
    "held": JointHeld(7, 0.785),
    "manipulability": Optimal(
        WeightedSum(((1.0, Manipulability()), (-0.01, JointCentering(np.zeros(7), np.ones(7))))), "maximize"
    ),
}


@pytest.mark.parametrize("which", sorted(PANDA_CONSTRAINTS))
def test_compiled_and_numpy_plan_the_panda_pose_task_alike(which: str) -> None:
    problem = xjac.load_task(TASKS / "panda_pose.yaml")
    if PANDA_CONSTRAINTS[which] is not None:
        problem = replace(problem, constraints={"c": PANDA_CONSTRAINTS[which]}, active="c")
    assert isinstance(backend_for(problem.chain, problem.constraint, "compiled", 1), Compiled)
    runs = [xjac.plan(replace(problem, settings=replace(problem.settings, kernel=k))) for k in ("compiled", "numpy")]
    a, b = runs
    assert a.status == b.status and a.samples == b.samples
    assert [type(e).__name__ for e in a.events] == [type(e).__name__ for e in b.events]
    assert all(abs(x.time - y.time) < 1e-7 for x, y in zip(a.events, b.events, strict=True))
    assert [v.kind for v in a.violations] == [v.kind for v in b.violations]
    assert np.max(np.abs(a.theta - b.theta)) < 1e-9
    assert np.max(np.abs(a.tracking_error - b.tracking_error)) < problem.settings.tolerance * problem.chain.reach
    assert np.max(np.abs(a.sigma_min_Je - b.sigma_min_Je)) < 1e-8
    assert np.max(np.abs(a.tip[:, :3] - b.tip[:, :3])) < 1e-9
    # the orientation as rotations: at a half turn (this gripper points down) the log map's axis
    # sign is free, and round-off picks it
    assert np.max(np.abs(rotation_matrix(a.tip[:, 3:]) - rotation_matrix(b.tip[:, 3:]))) < 1e-9


@pytest.mark.parametrize("task", ["panda_line.yaml", "iiwa_arc.yaml"])
def test_compiled_and_numpy_plan_a_position_task_with_four_spare_freedoms_alike(task: str) -> None:
    """A 7-joint position task (n - m = 4): the compiled kernel's null basis is numpy's, column by
    column, so the plans agree sample by sample."""
    problem = xjac.load_task(TASKS / task)
    assert problem.chain.redundancy == 4
    if not isinstance(backend_for(problem.chain, problem.constraint, "compiled", 1), Compiled):
        pytest.skip(f"{task}: its constraint is not one the compiled kernel knows")
    a, b = _both_ways(problem)
    assert np.max(np.abs(a.sigma_min_Je - b.sigma_min_Je)) < 1e-8


def test_auto_takes_the_compiled_kernel_on_a_urdf_arm_from_its_measured_break_even() -> None:
    """`auto` on a URDF arm: from AUTO_SPATIAL_HEAVY samples where a manipulability or clearance term
    is in the criterion (numpy costs 250-2,000 us a sample there), from AUTO_SPATIAL_LIGHT for the
    light criteria; a planar chain keeps AUTO_SAMPLES (test_backends); what the kernel does not know, numpy."""
    panda = xjac.load_task(TASKS / "panda_pose.yaml").chain
    centering = Optimal(JointCentering(np.zeros(7), np.ones(7)))
    heavy = [
        Optimal(Manipulability()),
        Optimal(ObstacleClearance("point", np.ones(3), np.zeros(3), (3, 4, 5))),
        Optimal(WeightedSum(((1.0, JointCentering(np.zeros(7), np.ones(7))), (0.1, Manipulability())))),
    ]
    assert AUTO_SPATIAL_HEAVY < AUTO_SPATIAL_LIGHT < AUTO_SAMPLES
    assert isinstance(backend_for(panda, centering, "auto", AUTO_SPATIAL_LIGHT - 1), NumpyBackend)
    assert isinstance(backend_for(panda, centering, "auto", AUTO_SPATIAL_LIGHT), Compiled)
    for constraint in heavy:
        assert auto_samples(panda, constraint) == AUTO_SPATIAL_HEAVY
        assert isinstance(backend_for(panda, constraint, "auto", AUTO_SPATIAL_HEAVY - 1), NumpyBackend)
        assert isinstance(backend_for(panda, constraint, "auto", AUTO_SPATIAL_HEAVY), Compiled)
    assert isinstance(backend_for(panda, centering, "numpy", 10**7), NumpyBackend)
    assert isinstance(backend_for(panda, Optimal(Sin2()), "auto", 10**7), NumpyBackend)  # the kernel does not know it
    drill = xjac.load_task(TASKS / "ur5_drill.yaml")  # a tool axis (m = 5), joint centering
    assert isinstance(backend_for(drill.chain, drill.constraint, "auto", AUTO_SPATIAL_LIGHT - 1), NumpyBackend)
    assert isinstance(backend_for(drill.chain, drill.constraint, "auto", AUTO_SPATIAL_LIGHT), Compiled)
