"""atlas.py: the paper's statements about the sheets, the planner's hits predicted, counts that
agree with `xjac sheets` wherever the count is locally constant."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS, UNIT3, examples
from xjac.arrays import wrap
from xjac.errors import PlanningError
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.redundancy.constraints import JointEquality, Optimal, Stack, TipNormalThrough
from xjac.redundancy.criteria import Sin2
from xjac.resolve.planner import plan
from xjac.section4.atlas import atlas, kinematic_radii, path_crossings, preimage_counts
from xjac.section4.sheets import Continuum, preimages
from xjac.task.entry import load_task

EQUAL = JointEquality((2, 3))


def test_theta2_equals_theta3_has_four_preimages_near_the_base_and_two_farther_out() -> None:
    near = preimage_counts(UNIT3, EQUAL, np.array([[0.3, 0.0], [0.0, 0.5], [-0.4, -0.3]]))
    far = preimage_counts(UNIT3, EQUAL, np.array([[2.5, 0.0], [0.0, -2.2], [1.5, 1.5]]))
    assert near.tolist() == [4.0, 4.0, 4.0] and far.tolist() == [2.0, 2.0, 2.0]
    result = atlas(UNIT3, EQUAL, 40)
    assert set(np.unique(result.counts[~np.isnan(result.counts)]).tolist()) >= {2.0, 4.0}


@pytest.mark.parametrize(
    ("task", "constraint"), [("ex3_1_closed_chain.yaml", "equal23"), ("ex3_2_singular.yaml", "avoid_post")]
)
def test_the_planners_hits_are_predicted_crossings(task: str, constraint: str) -> None:
    problem = load_task(TASKS / task).problem
    run = plan(problem)
    t = np.linspace(0.0, problem.path.duration, 801)
    tips, _ = problem.path.reference(t)
    crossings = path_crossings(problem.chain, problem.constraints[constraint], t, tips, kinematic_radii(problem.chain))
    assert run.singularities
    for hit in run.singularities:
        nearest = min(crossings, key=lambda c: abs(c.time - hit.time))
        assert abs(nearest.time - hit.time) < 0.01 and nearest.kind == hit.hit_kind
        assert np.linalg.norm(np.array(nearest.tip) - np.array(hit.tip)) < 0.02


def test_for_theta2_equals_theta3_the_base_is_where_the_sheets_meet() -> None:
    """The paper: the algorithmic set of theta2 = theta3 is where the tip meets the base. There the
    preimages form a continuum (the folded triangle), so the count at the base is far above the 4
    of its neighbourhood; a path through the base meets it at one point without the count changing
    on either side, so it is predicted only where a path sample lands on the base (the planner finds
    it by det J_e's sign: ex3_1_closed_chain's hit at t = 1 s)."""
    around = 0.05 * np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])
    assert preimage_counts(UNIT3, EQUAL, around).tolist() == [4.0] * 4
    assert preimage_counts(UNIT3, EQUAL, np.zeros((1, 2)))[0] != 4.0  # G = 0 all around the loop there
    problem = load_task(TASKS / "ex3_1_closed_chain.yaml").problem
    t = np.linspace(0.0, problem.path.duration, 401)  # t = 1 s, the base, is a sample
    tips, _ = problem.path.reference(t)
    crossings = path_crossings(problem.chain, EQUAL, t, tips, kinematic_radii(problem.chain))
    assert crossings and all(np.linalg.norm(c.tip) < 0.01 for c in crossings)
    [hit] = plan(problem).singularities
    assert abs(hit.time - 1.0) < 1e-6 and np.linalg.norm(hit.tip) < 1e-6


constraints = st.sampled_from(
    [
        EQUAL,
        JointEquality((1, 3)),
        Optimal(Sin2(), "maximize"),
        TipNormalThrough(np.array([2.5, 0.3])),
        TipNormalThrough(np.array([0.2, -1.4])),
    ]
)
radius = st.floats(0.15, 2.85)
angle = st.floats(-np.pi, np.pi)


@settings(max_examples=40, deadline=None)
@given(constraints, radius, angle)
# 1e-5 inside the kinematic radius 1, where the loops join: 360 samples per loop counted 3 (an odd
# count is impossible on closed loops); recounted on a finer loop it is 4
@example(EQUAL, 0.99999, 3.0)
# the self-motion races past a near-singular configuration there: `preimages` skipped the sign
# change of G across that long step as if it were a gap, and found 10 of the 12 (the atlas: 12)
@example(Optimal(Sin2(), "maximize"), 0.999, 0.0)
def test_counts_are_even_and_agree_with_sheets_where_locally_constant(constraint, r, a) -> None:  # noqa: ANN001
    point = r * np.array([np.cos(a), np.sin(a)])
    around = point + 0.01 * np.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1]])
    counts = preimage_counts(UNIT3, constraint, around)
    assert all(np.isnan(c) or c % 2 == 0 for c in counts)  # sign changes around closed loops
    assume(len(set(counts.tolist())) == 1 and not np.isnan(counts[0]))
    try:
        found = preimages(UNIT3, constraint, point)
    except Continuum:
        return
    assert len(found) == counts[0]


def test_the_command_writes_json_and_refuses_a_task_without_a_two_dimensional_g(tmp_path) -> None:  # noqa: ANN001
    xjac = shutil.which("xjac")
    assert xjac
    done = subprocess.run(
        [xjac, "atlas", str(TASKS / "ex3_2_singular.yaml"), "--grid", "30", "--json"],
        capture_output=True,
        text=True,
    )
    document = json.loads(done.stdout)
    assert done.returncode == 0 and document["constraint"] == "avoid_post" and document["path_crossings"]
    [hit] = document["predicted_hits"]  # of two fold meetings, the one on the start's branch
    assert hit["kind"] == "algorithmic" and abs(hit["time"] - 1.5628) < 1e-3
    assert [c["on_start_branch"] for c in document["curve_crossings"]] == [False, True]
    assert {"2", "4"} <= set(document["cells_by_preimages"])
    done = subprocess.run([xjac, "atlas", str(TASKS / "tray_level.yaml")], capture_output=True, text=True)
    assert done.returncode == 4  # a tip orientation task: G = 0 is one-dimensional over (x, y, psi)
    [line] = done.stderr.strip().splitlines()
    assert "three-bar" in line and "four-link chain with two" in line


# --- critical curves traced by continuation (section4/curves.py) -----------------------------------


def _on_the_curve(chain, constraint, curve) -> None:  # noqa: ANN001
    from xjac.section4.curves import _residual

    assert np.max(np.abs(_residual(chain, constraint, curve.joints))) < 1e-9  # G = 0 and det J_e = 0
    np.testing.assert_allclose(Kinematics(chain, curve.joints).tip, curve.tips, atol=1e-12)
    step = np.max(np.abs(wrap(np.diff(curve.joints, axis=0))), axis=-1)
    assert np.all(step < 0.05)  # a polyline of short steps, not points scattered over G = 0


def test_the_theta2_equals_theta3_curves_are_the_papers() -> None:
    """Unit three-bar, theta2 = theta3: the count drops from 4 to 2 across |x| = 1 (a kinematic
    circle), the outer boundary |x| = 3 is kinematic, and the base is an algorithmic singularity."""
    from xjac.section4.curves import critical_curves

    curves = critical_curves(UNIT3, EQUAL)
    radii = {}
    for curve in curves:
        _on_the_curve(UNIT3, EQUAL, curve)
        r = np.linalg.norm(curve.tips, axis=-1)
        assert np.ptp(r) < 1e-9  # each is a circle about the base (or the base itself)
        radii.setdefault(round(float(r[0]), 6), set()).add(curve.kind)
    assert radii == {0.0: {"algorithmic"}, 1.0: {"kinematic"}, 3.0: {"kinematic"}}
    [inner] = [c for c in curves if abs(np.linalg.norm(c.tips[0]) - 1.0) < 1e-6]
    assert sorted(inner.sides(lambda p: preimage_counts(UNIT3, EQUAL, p), 3e-3)) == [2.0, 4.0]


def test_the_fold_example_3_2_plans_into_lies_on_a_traced_curve() -> None:
    from xjac.section4.curves import critical_curves

    problem = load_task(TASKS / "ex3_2_singular.yaml").problem
    constraint = problem.constraints[problem.active]
    curves = critical_curves(problem.chain, constraint)
    for curve in curves:
        _on_the_curve(problem.chain, constraint, curve)
    [hit] = plan(problem).singularities
    nearest = min(curves, key=lambda c: c.distance(np.array(hit.tip)))
    assert nearest.distance(np.array(hit.tip)) < 1e-3 and nearest.kind == "algorithmic"
    # the paper: Example 3.2's algorithmic singularities are where G = 0 and sin theta2 = 0 (away from
    # the tip standing on the point p itself, where G vanishes for every orientation of the last link)
    algorithmic = np.array(nearest.kinds) == "algorithmic"
    assert np.max(np.abs(np.sin(nearest.joints[algorithmic, 1]))) < 1e-9
    # a fold is a boundary between sheets: the labels either side of it differ somewhere along it
    assert any(left != right for left, right in nearest.either_side)
    assert any(curve.sides(lambda p: preimage_counts(problem.chain, constraint, p), 3e-3) for curve in curves)


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(constraints)
def test_every_traced_point_is_on_g_and_det_je_zero(constraint) -> None:  # noqa: ANN001
    from xjac.section4.curves import critical_curves

    for curve in critical_curves(UNIT3, constraint):
        _on_the_curve(UNIT3, constraint, curve)
        assert set(curve.sheets) <= {"I", "II", "III", "IV", "A", "B", "C", "D"}
        assert len(curve.kinds) == len(curve.joints)


def test_the_atlas_command_reports_the_curves(tmp_path) -> None:  # noqa: ANN001
    done = subprocess.run(
        [shutil.which("xjac"), "atlas", str(TASKS / "ex3_2_singular.yaml"), "--json", "--grid", "30"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    curves = json.loads(done.stdout)["critical_curves"]
    assert curves and all(c["kind"] in ("algorithmic", "kinematic") and len(c["tips"]) > 10 for c in curves)
    assert any(c["preimages_either_side"] == [2, 0] or c["preimages_either_side"] == [0, 2] for c in curves)


@pytest.mark.parametrize(("task", "within"), [("ex3_2_singular.yaml", 1e-3), ("ex3_1_closed_chain.yaml", 1e-6)])
def test_the_path_meets_the_traced_curves_where_the_plan_hits(task: str, within: float) -> None:
    """Example 3.2's fold, and Example 3.1's base (sheets cross there with 2 preimages on either side,
    so no count change predicts it): both from the traced curves, before planning."""
    from xjac.section4.curves import critical_curves, path_meetings

    problem = load_task(TASKS / task).problem
    constraint = problem.constraints[problem.active]
    t = np.linspace(0.0, problem.path.duration, 1301)
    tips, _ = problem.path.reference(t)
    meetings = path_meetings(critical_curves(problem.chain, constraint), t, tips, 1e-6 * problem.chain.reach)
    hits = plan(problem).singularities
    assert hits and all(min(abs(m.time - hit.time) for m in meetings) < within for hit in hits)


# --- four links with two constraint equations ------------------------------------------------------

UNIT4 = Chain(np.ones(4))
EVEN = Stack((JointEquality((2, 3)), JointEquality((3, 4))))


def _fold_radius() -> float:
    """theta2 = theta3 = theta4 = alpha: |x| = |sin 2 alpha / sin(alpha / 2)|, whose largest value
    for alpha in (pi/2, pi) is the fold between six preimages and two."""
    alpha = np.linspace(np.pi / 2, np.pi, 2_000_001)
    return float(np.max(np.abs(np.sin(2 * alpha) / np.sin(alpha / 2))))


def _even_bend_count(radius: float) -> int:
    """Preimages of the even bend at distance `radius`: the alpha in (-pi, pi] with |x(alpha)| = r."""
    alpha = np.linspace(-np.pi, np.pi, 400_001)[1:]
    values = np.abs(np.sin(2 * alpha) / np.sin(np.where(alpha == 0, 1.0, alpha / 2))) - radius
    values[np.abs(alpha) < 1e-12] = 4.0 - radius
    return int(np.sum(np.sign(values) != np.sign(np.roll(values, -1))))


@settings(max_examples=40, deadline=None)
@given(st.floats(0.05, 3.95), st.floats(-np.pi, np.pi), st.sampled_from([1.0, 1e-3, 250.0]))
def test_four_links_even_bend_counts_are_the_closed_form_ones(radius: float, bearing: float, unit: float) -> None:
    assume(abs(radius - _fold_radius()) > 0.01)
    chain = Chain(np.full(4, unit))
    point = unit * radius * np.array([[np.cos(bearing), np.sin(bearing)]])
    assert preimage_counts(chain, EVEN, point)[0] == _even_bend_count(radius)
    assert _even_bend_count(radius) == (6 if radius < _fold_radius() else 2)


@pytest.mark.slow
def test_four_links_even_bend_curves_are_the_fold_the_base_and_the_outer_boundary() -> None:
    from xjac.section4.curves import critical_curves

    curves = critical_curves(UNIT4, EVEN)
    for curve in curves:
        _on_the_curve(UNIT4, EVEN, curve)
    radii = [np.linalg.norm(curve.tips, axis=-1) for curve in curves]
    fold = [c for c, r in zip(curves, radii, strict=True) if np.allclose(r, _fold_radius(), atol=1e-9)]
    base = [c for c, r in zip(curves, radii, strict=True) if np.max(r) < 1e-9]
    outer = [c for c, r in zip(curves, radii, strict=True) if np.allclose(r, 4.0, atol=1e-9)]
    assert len(fold) + len(base) + len(outer) == len(curves)
    assert fold and all(c.kind == "algorithmic" and c.closed for c in fold)  # J has full rank on the fold
    assert base and all(c.kind == "algorithmic" for c in base)
    assert outer and all(c.kind == "kinematic" for c in outer)
    assert {c.sheets[0] for c in fold} == {"+++", "---"}  # the bend's sign: one fold each way
    result = atlas(UNIT4, EVEN, 24)
    assert set(np.unique(result.counts[np.isfinite(result.counts)])) == {2.0, 6.0}
    assert kinematic_radii(UNIT4) == (0.0, 2.0, 4.0)


@pytest.mark.slow
def test_four_links_the_plan_stops_where_the_atlas_says() -> None:
    """tasks/four_link_atlas.yaml: out through the fold from the curled branch; the traced fold meets
    the path where the planner hits its algorithmic singularity, on the same sheet and branch."""
    from xjac.section4.curves import critical_curves, path_meetings

    problem = load_task(TASKS / "four_link_atlas.yaml").problem
    constraint = problem.constraints[problem.active]
    t = np.linspace(0.0, problem.path.duration, 2001)
    tips, _ = problem.path.reference(t)
    meetings = path_meetings(critical_curves(problem.chain, constraint), t, tips, 1e-6 * problem.chain.reach)
    crossings = path_crossings(problem.chain, constraint, t, tips, kinematic_radii(problem.chain))
    [hit] = plan(problem).singularities
    assert hit.hit_kind == "algorithmic"
    near = [m for m in meetings if abs(m.time - hit.time) < 1e-3]
    assert near and any(np.max(np.abs(wrap(np.array(m.joints) - np.array(hit.joints)))) < 0.05 for m in near)
    assert [(c.before, c.after) for c in crossings] == [(6.0, 2.0)] and abs(crossings[0].time - hit.time) < 2e-3


@pytest.mark.parametrize(
    ("task", "within"),
    [
        ("ex3_2_singular.yaml", 1e-3),
        ("ex3_1_closed_chain.yaml", 1e-6),
        ("four_link_atlas.yaml", 1e-3),
        ("ex3_1_manipulability.yaml", 0.0),  # it meets four fold curves, all on other branches
    ],
)
def test_the_hits_predicted_on_the_start_branch_are_the_plans(task: str, within: float) -> None:
    """Of all the path's meetings with traced curves, those on the branch the plan starts on: the
    first of them is where the plan (on_singularity: stop) stops; with none, the plan has no hit."""
    from xjac.resolve.predict import on_start_branch, start_branch
    from xjac.section4.curves import critical_curves, path_meetings

    problem = load_task(TASKS / task).problem
    constraint = problem.constraints[problem.active]
    t = np.linspace(0.0, problem.path.duration, max(200, int(problem.path.duration * 400)))
    tips, _ = problem.path.reference(t)
    curves = critical_curves(problem.chain, constraint)
    meetings = path_meetings(curves, t, tips, 1e-6 * problem.chain.reach)
    on = on_start_branch(meetings, curves, t, start_branch(problem, problem.active, t, tips))
    predicted = [m for m, yes in zip(meetings, on, strict=True) if yes]
    hits = plan(problem).singularities
    assert problem.settings.on_singularity == "stop" or not hits
    if task == "ex3_1_manipulability.yaml":
        assert meetings and not predicted and not hits
        return
    assert predicted and len(hits) == 1
    assert abs(predicted[0].time - hits[0].time) < within
    assert len(predicted) < len(meetings)  # each example meets another branch's curve too


PREDICTED = {"eq": EQUAL, "tnt": TipNormalThrough(np.array([2.5, 0.0])), "sin2": Optimal(Sin2())}
_CURVES: dict[str, list] = {}


def _predicted_against_planned(name: str, r0: float, a0: float, r1: float, a1: float, guess: list[float]) -> None:
    from xjac.paths import Line, PathSegment, TipPath
    from xjac.problem import Initial, Problem, Settings
    from xjac.resolve.predict import on_start_branch, predicted_hits, start_branch
    from xjac.section4.curves import critical_curves, path_meetings

    constraint = PREDICTED[name]
    x0, x1 = r0 * np.array([np.cos(a0), np.sin(a0)]), r1 * np.array([np.cos(a1), np.sin(a1)])
    problem = Problem(
        name="predicted",
        chain=UNIT3,
        path=TipPath((PathSegment(Line(x0, x1), 0.0, 2.0, "linear"),)),
        constraints={"c": constraint},
        active="c",
        initial=Initial(guess=np.array(guess)),
        settings=Settings(rate=100.0, on_singularity="stop"),
    )
    try:
        hits = plan(problem).singularities
    except PlanningError:  # no start on this constraint: nothing to predict either
        return
    t = np.linspace(0.0, 2.0, 800)
    tips, _ = problem.path.reference(t)
    curves = _CURVES.setdefault(name, critical_curves(UNIT3, constraint))
    meetings = path_meetings(curves, t, tips, 1e-6 * UNIT3.reach)
    branch = start_branch(problem, "c", t, tips)
    predicted = predicted_hits(problem, meetings, on_start_branch(meetings, curves, t, branch), t, branch)
    assert bool(predicted) == bool(hits), (predicted, hits)
    if hits:
        assert abs(predicted[0].time - hits[0].time) < 5e-3
        assert predicted[0].kind == hits[0].hit_kind


@settings(max_examples=examples(5, 12), deadline=None, derandomize=True)  # 5 drawn (12 deep) + 6 kept: CI time
@given(
    st.sampled_from(sorted(PREDICTED)),
    st.floats(0.3, 2.8),
    st.floats(-3.1, 3.1),
    st.floats(0.3, 2.8),
    st.floats(-3.1, 3.1),
    st.lists(st.floats(-3, 3), min_size=3, max_size=3),
)
# the planner's trace jumped onto the other branch where the line passes 6 mm from the base (theta1
# turns by pi there) and reported the sign change of det J_e across the jump as a crossing: the
# distance test in continuation._reject
@example("eq", 0.7046859355570665, 0.7046859355570665, 1.5, -2.4486384694682894, [-0.2316, 2.0590, -2.3512])
# two branches 0.04 rad apart where sigma_min(J_e) = 0.006: the trace jumped between them (steps
# are now at most 2 sigma_min(J_e) long there)
@example("sin2", 1.7855414168834456, 0.0, 1.7855414168834456, 2.4386736827952493, [2.4387, 2.4387, 1.7855])
# a kinematic singularity on an optimality condition, which continuation cannot trace (N is
# undefined there): predicted by where the start's branch ends
@example("sin2", 0.9492073648408521, 0.0, 1.9436863757138312, 0.0, [-1.203e-07, -2.7550, -2.0995])
# a start already within the singularity threshold (the tip at radius 0.99999 of the unit three-bar):
# the planner does not count that stretch as a hit, and the prediction does not either
@pytest.mark.slow
@example("sin2", 0.99999, -2.7414626223487915, 2.063158299320554, 0.8950336917239952, [0.8137, -2.9341, 0.0])
def test_the_atlas_predicts_the_first_hit_of_random_plans(name, r0, a0, r1, a1, guess) -> None:  # noqa: ANN001
    """Random lines, constraints and start branches on the unit three-bar: the first hit the atlas
    predicts on the start's branch is the plan's first hit (kind, time to 5e-3 s), or neither has one."""
    _predicted_against_planned(name, r0, a0, r1, a1, guess)


# --- bounded: refused before it starts when its measured cost is over --max-seconds, stopped past it


def test_an_atlas_over_its_limit_is_refused_before_it_starts(tmp_path) -> None:  # noqa: ANN001
    """tasks/avoid_class2.yaml (obstacle clearance) ran 300 s at 7.5 GB: its cost is measured on
    three of its points, and at grid 200 (about 40,000 points: some 800 s) it is over the default
    120 s and refused in one line within seconds."""
    import time

    from tests.conftest import run_xjac

    plot = tmp_path / "atlas.png"
    started = time.monotonic()
    done = run_xjac("atlas", str(TASKS / "avoid_class2.yaml"), "--grid", "200", "--plot", str(plot), timeout=60)
    assert time.monotonic() - started < 30
    assert done.returncode == 4 and done.stdout == ""
    [line] = done.stderr.strip().splitlines()
    assert line.startswith("(command line):1:1: --max-seconds: the atlas would take about ")
    assert "more than its limit of 120 s; lower --grid or raise --max-seconds" in line
    assert not plot.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_an_atlas_that_runs_past_its_limit_stops_there_in_bounded_memory(tmp_path) -> None:  # noqa: ANN001
    """The same task at grid 10 passes the estimate on an idle machine (about 13 s: most of its 260 s
    are in the critical curves, which the estimate does not see): it stops at its limit of 40 s, one line,
    nothing written, under 1 GB resident (it held 7.4 GB: the obstacle criterion's batches are now
    sized by their measured memory)."""
    import subprocess
    import sys
    import tempfile
    import time
    from pathlib import Path

    from tests.conftest import SCRIPT

    plot = tmp_path / "atlas.png"
    # the atlas's own peak memory: RUSAGE_CHILDREN of this worker counts every child it ever ran
    # (a CI run failed at 1,009 MB from another test's child), so a one-child wrapper measures it
    measure = (
        "import resource, subprocess, sys; done = subprocess.run(sys.argv[2:]); "
        "open(sys.argv[1], 'w').write(str(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)); "
        "sys.exit(done.returncode)"
    )
    with tempfile.TemporaryDirectory() as aside:
        peak_file = Path(aside) / "maxrss"
        started = time.monotonic()
        done = subprocess.run(
            [sys.executable, "-c", measure, str(peak_file), SCRIPT, "atlas", str(TASKS / "avoid_class2.yaml"),
             "--grid", "10", "--max-seconds", "40", "--plot", str(plot)],
            capture_output=True, text=True, timeout=180,
        )  # fmt: skip
        took = time.monotonic() - started
        peak_kb = int(peak_file.read_text())
    assert done.returncode == 4, done.stderr
    [line] = done.stderr.strip().splitlines()
    # Which of the two documented refusals comes depends on the machine's speed (at load 9-12 the
    # measured estimate is 42 s and refuses it up front): either holds the bound, neither writes.
    if line.startswith("(command line):1:1: --max-seconds: the atlas would take about "):
        assert took < 40
    else:
        assert line.startswith("(command line):1:1: --max-seconds: the atlas ran past its limit of 40 s (")
        assert 40 <= took < 40 + 60  # the limit, start-up and one batch, on a busy machine
    assert not plot.exists() and list(tmp_path.iterdir()) == []
    assert peak_kb < 1_000_000  # KB, the atlas process alone


THREE_BAR_ATLAS = """name: atlas_case
mechanism: {{links: [{r1}, {r2}, {r3}]}}
path:
  start: [{x0}, {y0}]
  segments: [{{line: {{to: [{x1}, {y1}]}}, duration: 1.0}}]
initial: {{auto: true}}
redundancy:
  constraints:
    c: {constraint}
"""


@pytest.mark.slow
@settings(max_examples=12, deadline=None)
@given(
    st.lists(st.floats(0.3, 1.5), min_size=3, max_size=3),
    st.sampled_from(
        [
            "{joint_equality: [2, 3]}",
            "{optimal: {criterion: {sin2: {}}, goal: maximize}}",
            "{optimal: {criterion: {link_line_distance: {link: 3, point: [0.4, 0.1]}}, goal: maximize}}",
        ]
    ),
    st.integers(10, 60),
    st.floats(0.0, 1.0),
)
# CI's draw: the start and the segment both inside the core, two lines (one was a repeat of the start)
@example([1.5, 0.5, 0.375], "{optimal: {criterion: {sin2: {}}, goal: maximize}}", 10, 0.0)
def test_random_atlases_end_within_their_bound(links: list[float], constraint: str, grid: int, u: float) -> None:
    """Random three-bars, constraints and grids with a 4 s limit: each one ends (0, or 4 with one
    line) within the limit and a batch, and never with a traceback or NaN in its document."""
    import tempfile
    import time
    from pathlib import Path

    from tests.conftest import run_xjac

    reach = sum(links)
    x0, x1 = 0.5 * reach * (0.5 + 0.5 * u), 0.5 * reach * (0.9 - 0.5 * u)
    text = THREE_BAR_ATLAS.format(
        r1=links[0], r2=links[1], r3=links[2], x0=x0, y0=0.1, x1=x1, y1=0.3 * reach, constraint=constraint
    )
    with tempfile.TemporaryDirectory() as folder:
        task = Path(folder) / "atlas_case.yaml"
        task.write_text(text)
        started = time.monotonic()
        done = run_xjac("atlas", str(task), "--grid", str(grid), "--max-seconds", "4", "--json", timeout=120)
        took = time.monotonic() - started
    assert done.returncode in (0, 4), done.stderr
    assert "Traceback" not in done.stderr
    if done.returncode == 0:
        assert "NaN" not in done.stdout and json.loads(done.stdout)["grid"] == grid
    else:
        # one marked line per fault: FILE:LINE:COL: field: problem (the over-budget refusal is one)
        lines = done.stderr.strip().splitlines()
        assert lines and all(re.match(r"^.+:\d+:\d+: [\w.\-]+: \S", line) for line in lines), done.stderr
        assert len(set(lines)) == len(lines), done.stderr
    assert took < 4 + 20


def test_an_atlas_whose_path_passes_unresolved_counts_has_no_nan_crossing() -> None:
    """The audit's three-bar (tests/found_tasks): its path crosses points whose preimage count is
    unresolved (nan), and `atlas --json` ended in a traceback on a NaN crossing. A crossing is now
    between resolved counts only."""
    import json

    from tests.conftest import ROOT, run_xjac

    done = run_xjac("atlas", str(ROOT / "tests" / "found_tasks" / "atlas_nan_three_bar.yaml"), "--json", timeout=300)
    assert done.returncode == 0, done.stderr
    document = json.loads(done.stdout, parse_constant=lambda name: pytest.fail(f"{name} in the atlas document"))
    crossings = document["path_crossings"]
    assert crossings and all(c["before"] != c["after"] for c in crossings)
    assert all(c["before"] % 2 == 0 and c["after"] % 2 == 0 for c in crossings)  # counts on loops are even
    times = [c["time"] for c in crossings]
    assert times == sorted(times)
