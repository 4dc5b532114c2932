"""The verdict holds between samples: a link that sweeps through an obstacle, or a joint that passes
its limit, between two samples that are both fine is a violation (exit 3), never exit 0."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from tests.conftest import UNIT3, examples
from tests.kinematics.test_spatial import random_urdfs
from xjac.errors import InputError, PlanningError
from xjac.kinematics.chain import Chain
from xjac.obstacles.disks import Disk, clearances
from xjac.paths import Arc, Line, PathSegment, TipPath
from xjac.problem import Initial, Problem, Settings
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.criteria import Sin2
from xjac.reporting.report import plan_report, summary_lines
from xjac.resolve.checks.between import lever_arms
from xjac.resolve.planner import plan
from xjac.task.urdf_read import read_urdf


def _sin2(
    name: str,
    chain: Chain,
    path: TipPath,
    guess: np.ndarray,
    rate: float,
    on_singularity: str = "stop",
    obstacles: tuple[Disk, ...] = (),
    limits: np.ndarray | None = None,
) -> Problem:
    """A task of this file: sin2 maximized along `path` from near `guess`."""
    return Problem(
        name=name,
        chain=chain,
        path=path,
        constraints={"c": Optimal(Sin2(), "maximize")},
        active="c",
        initial=Initial(guess=guess),
        settings=Settings(rate=rate, on_singularity=on_singularity),
        obstacles=obstacles,
        joint_limits=limits,
    )


def _sweep(rate: float, obstacles: tuple[Disk, ...] = (), limits: np.ndarray | None = None) -> Problem:
    """The unit three-bar's tip half way round the base in one second (a wide sweep per sample)."""
    path = TipPath((PathSegment(Arc(np.array([2.5, 0.0]), np.zeros(2), np.pi), 0.0, 1.0, "linear"),))
    return _sin2("sweep", UNIT3, path, np.array([-0.7, 0.7, 0.7]), rate, obstacles=obstacles, limits=limits)


def _on_the_path(run, time: float, link: int, radius: float) -> Disk:  # noqa: ANN001
    """A disk centred on `link` (1-based) of the fine run at `time`."""
    k = int(np.argmin(np.abs(run.t - time)))
    p = UNIT3.joint_positions(run.theta[k])
    return Disk("post", 0.5 * (p[link - 1] + p[link]), radius)


def test_a_link_sweeping_through_a_disk_between_two_clear_samples_is_a_collision() -> None:
    fine = plan(_sweep(200.0))
    disk = _on_the_path(fine, 0.5, 2, 0.05)
    coarse = plan(_sweep(1.0, (disk,)))  # samples at t = 0 and 1 only
    assert coarse.t.tolist() == [0.0, 1.0]
    assert all(a.min_clearance > 0 for a in coarse.approaches)  # both samples are clear
    assert not coarse.acceptable
    [found] = [v for v in coarse.violations if v.kind == "collision"]
    assert "between samples" in found.where and found.worst_value < 0 and 0.0 < found.first_time < 1.0
    assert abs(found.worst_time - 0.5) < 0.15
    problem = _sweep(1.0, (disk,))
    lines = summary_lines(plan_report(coarse, "sweep.yaml", None, problem).as_dict())
    [line] = [text for text in lines if text.startswith("  obstacle post:")]
    assert line.startswith("  obstacle post: TOUCHES between samples, least clearance")  # it said "clear" (issue 35)


def _in_and_out(rate: float, limits: np.ndarray | None = None) -> Problem:
    """The tip straight in towards the base and back out: the elbow bends, then straightens."""
    out, back = np.array([2.5, 0.3]), np.array([1.2, 0.3])
    path = TipPath(
        (PathSegment(Line(out, back), 0.0, 1.0, "min_jerk"), PathSegment(Line(back, out), 1.0, 1.0, "min_jerk"))
    )
    return _sin2("in_and_out", UNIT3, path, np.array([-0.7, 0.7, 0.7]), rate, limits=limits)


def test_a_joint_passing_its_limit_between_samples_is_a_violation() -> None:
    fine = plan(_in_and_out(200.0))
    bend = fine.theta[:, 1]
    assert 0 < int(np.argmax(np.abs(bend))) < len(bend) - 1  # joint 2 bends most in the middle
    peak = float(bend[np.argmax(np.abs(bend))])
    limits = np.tile([-3.0, 3.0], (3, 1))
    limits[1] = [-3.0, 0.5 * (bend[0] + peak)] if peak > 0 else [0.5 * (bend[0] + peak), 3.0]
    assert plan(_in_and_out(200.0, limits)).violations  # the fine plan sees it at its samples
    coarse = plan(_in_and_out(0.5, limits))  # samples at t = 0 and 2 only: both inside the limits
    assert coarse.t.tolist() == [0.0, 2.0]
    assert np.all((coarse.theta >= limits[:, 0]) & (coarse.theta <= limits[:, 1]))
    assert not coarse.acceptable
    assert any(v.kind == "joint_limit" and "between samples" in v.where for v in coarse.violations)


def test_a_clear_sweep_stays_exit_0() -> None:
    """No false alarm: a disk well away from the sweep leaves the verdict ok at any rate."""
    far = Disk("far", np.array([-2.9, -0.1]), 0.05)
    for rate in (1.0, 7.0, 50.0):
        assert plan(_sweep(rate, (far,))).acceptable


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.floats(0.05, 0.95), st.integers(1, 3), st.floats(0.01, 0.1), st.sampled_from([1.0, 2.0, 3.0, 5.0]))
def test_exit_0_never_passes_a_disk_the_path_runs_through(time: float, link: int, radius: float, rate: float) -> None:
    """A disk on the plan's own path (a link's middle at a random time of the fine plan): the coarse
    plan of the same task touches it, so it is never acceptable, whatever its samples show."""
    fine = plan(_sweep(200.0))
    disk = _on_the_path(fine, time, link, radius)
    try:
        coarse = plan(_sweep(rate, (disk,)))
    except PlanningError:
        return  # the start touches it: refused as unavoidable, never exit 0
    assert not coarse.acceptable, [v.message for v in coarse.violations]


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(drawn=random_urdfs(), seed=st.integers(0, 2**32 - 1))
def test_no_point_of_a_random_urdf_chain_moves_farther_than_the_lever_arm_bound(
    drawn: tuple[str, int], seed: int
) -> None:
    """The bound's lemma: along a chord theta0 -> theta1 every joint position (and the tip) stays
    within sum_l R_l |dtheta_l| of where it started, prismatic booms extended anywhere in their
    travel (issue 35: the arms were taken at theta = 0, a boom retracted)."""
    text, _ = drawn
    arm = read_urdf(Path("random.urdf"), "tip", raw=text.encode())
    chain = arm.chain
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(arm.limits[:, 0]), arm.limits[:, 0], -np.pi)
    high = np.where(np.isfinite(arm.limits[:, 1]), arm.limits[:, 1], np.pi)
    start = rng.uniform(low, high)
    end = np.clip(start + rng.normal(0.0, 0.3, chain.n), low, high)
    arms = lever_arms(chain)
    bound = float(np.abs(end - start) @ arms)
    s = np.linspace(0.0, 1.0, 33)[:, None]
    points = chain.joint_positions(start + s * (end - start))  # (33, n + 1, 3)
    moved = float(np.max(np.linalg.norm(points - points[:1], axis=-1)))
    assert moved <= bound * (1 + 1e-9) + 1e-12, (moved, bound)


def test_a_revolute_joint_before_an_extended_boom_has_the_boom_as_its_lever_arm() -> None:
    """The issue's arm: a base turning about z, a boom of travel 1.5 m out along x, a wrist."""
    text = """<robot name="boom"><link name="a"/><link name="b"/><link name="c"/><link name="tip"/>
<joint name="turn" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
<joint name="boom" type="prismatic"><parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
<limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
<joint name="wrist" type="revolute"><parent link="c"/><child link="tip"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>"""
    chain = read_urdf(Path("boom.urdf"), "tip", raw=text.encode()).chain
    arms = lever_arms(chain)
    assert arms[0] >= 1.8 - 1e-12  # 0.3 m to the boom and 1.5 m out; at theta = 0 it was 0.3
    extended = chain.joint_positions(np.array([0.0, 1.5, 0.0]))
    turned = chain.joint_positions(np.array([0.1, 1.5, 0.0]))
    assert np.linalg.norm(turned[-1] - extended[-1]) <= arms[0] * 0.1


def _depth_first(problem, method, constraint, margin, weights, span, ends, values, depth, per_tip, gains):  # noqa: ANN001
    """The refinement as it was written before it was batched: one interval, recursively, the left
    half first; the first broken middle (or unresolved last halving) is the answer. K of a half: the
    interval's from its samples, or the plan's speed gain at the half's ends where larger."""
    from xjac.resolve.checks.between import MAX_DEPTH, _middles, speed_gain, tip_length

    (t0, t1), (theta0, theta1), (m0, m1), (g0, g1) = span, ends, values, gains
    path = float(tip_length(problem, np.array([t0]), np.array([t1]))[0])
    bound = max(float(weights @ np.abs(theta1 - theta0)), max(per_tip, g0, g1) * path)
    if depth > 0 and m0 + m1 > bound:
        return None
    if depth >= MAX_DEPTH:
        return 0.5 * (t0 + t1), 0.5 * (m0 + m1 - bound)
    tm = 0.5 * (t0 + t1)
    reach = np.array([bound / float(np.min(weights))])
    theta_m = _middles(problem, method, [constraint], np.array([tm]), theta0[None], theta1[None], reach)[0]
    mm = float(margin(theta_m[None, :])[0])
    gm = float(speed_gain(problem, method, [constraint], theta_m[None, :], weights)[0])
    if mm < 0:
        return tm, mm
    halves = (((t0, tm), (theta0, theta_m), (m0, mm), (g0, gm)), ((tm, t1), (theta_m, theta1), (mm, m1), (gm, g1)))
    for span_, ends_, values_, gains_ in halves:
        found = _depth_first(
            problem, method, constraint, margin, weights, span_, ends_, values_, depth + 1, per_tip, gains_
        )
        if found is not None:
            return found
    return None


@example(rate=4.4765625, posts=[(0.75, 2, 0.095703125)])  # the gains at the middles were missing here
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.floats(1.0, 6.0),
    st.lists(st.tuples(st.floats(0.05, 1.0), st.integers(1, 3), st.floats(0.01, 0.3)), min_size=1, max_size=3),
)
def test_the_batched_refinement_finds_what_halving_one_interval_at_a_time_finds(
    rate: float, posts: list[tuple[float, int, float]]
) -> None:
    """Between-sample refinement, a level at a time over every interval in one batch, against the
    recursive one-interval-at-a-time halving it replaced (kept above as the reference): the same
    break (time and value) in every interval, on a sparse three-bar sweep past disks placed on its
    links at random times (each a sweep through, or a near miss)."""
    from xjac.obstacles.disks import clearances
    from xjac.resolve.checks.between import _refine, chain_lengths, motion, tip_length

    fine = plan(_sweep(100.0))
    disks = tuple(
        Disk(f"d{i}", _on_the_path(fine, when, link, radius).center, radius)
        for i, (when, link, radius) in enumerate(posts)
    )
    problem = _sweep(rate, disks)
    try:
        run = plan(problem)
    except PlanningError:
        event("no plan")
        return
    t, theta = run.t, run.theta
    if t.size < 2:
        event("one sample")
        return
    path = tip_length(problem, t[:-1], t[1:])
    constraint = problem.constraints["c"]
    bound = motion(problem, theta, path, chain_lengths(problem), "extended_jacobian", [constraint] * t.size)

    def margin(configurations: np.ndarray) -> np.ndarray:
        return clearances(problem.chain, configurations, disks).min(axis=(-1, -2))

    values = margin(theta)
    k = np.arange(t.size - 1)
    gains = bound.gains(k)
    batched = _refine(
        problem, "extended_jacobian", [constraint] * k.size, margin, bound.weights, (t[:-1], t[1:]),
        (theta[:-1], theta[1:]), (values[:-1], values[1:]), bound.per_tip, gains,
    )  # fmt: skip
    event(f"breaks found: {sum(hit is not None for hit in batched)}")
    for i in k.tolist():
        one = _depth_first(
            problem, "extended_jacobian", constraint, margin, bound.weights, (float(t[i]), float(t[i + 1])),
            (theta[i], theta[i + 1]), (float(values[i]), float(values[i + 1])), 0, float(bound.per_tip[i]),
            (float(gains[0][i]), float(gains[1][i])),
        )  # fmt: skip
        if one is None:
            assert batched[i] is None
        else:
            assert batched[i] is not None and batched[i][0] == pytest.approx(one[0], abs=1e-12)
            assert batched[i][1] == pytest.approx(one[1], rel=1e-9, abs=1e-12)


def _out_and_back(
    chain: Chain, start: np.ndarray, far: np.ndarray, rate: float, disks: tuple[Disk, ...] = ()
) -> Problem:
    """The tip from where `start` puts it to `far` in 0.5 s and back in 0.5 s (at rate 1, one
    interval whose two samples are the same configuration), sin2 maximized."""
    near = chain.joint_positions(start)[-1]
    path = TipPath(
        (PathSegment(Line(near, far), 0.0, 0.5, "min_jerk"), PathSegment(Line(far, near), 0.5, 0.5, "min_jerk"))
    )
    return _sin2("out_and_back", chain, path, start, rate, obstacles=disks)


def _farthest_link_middle(points: np.ndarray) -> tuple[int, int, float]:
    """(sample, link, distance) of the link middle (points (k, n + 1, d)) farthest from where it was
    at the first sample."""
    middles = 0.5 * (points[:, :-1] + points[:, 1:])
    moved = np.linalg.norm(middles - middles[:1], axis=-1)
    k, link = np.unravel_index(int(np.argmax(moved)), moved.shape)
    return int(k), int(link), float(moved[k, link])


# found by this test's hunt on the code before speed_gain (the bound took K from the samples alone:
# at rate 1 their chord shows no motion, and each plan said exit 0 through the disk)
@pytest.mark.slow
@example([1.182, 0.478, 0.729, 0.647], [0.569, -1.249, -1.998, -0.117], [-0.1109, -0.0585])
@example([1.094, 0.487, 0.805, 1.0, 1.137], [1.867, -1.822, 1.459, 0.877, -0.392], [-0.1757, 0.2602])
@example([1.193, 0.338, 1.044], [2.176, 2.01, 1.075], [0.2071, 0.6859])
@example([0.831, 0.752, 0.334, 0.392, 0.772], [1.78, -0.337, -2.481, -1.438, 1.3], [0.1825, -0.0504])
@settings(max_examples=examples(6, 40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.floats(0.3, 1.2), min_size=3, max_size=5),
    st.lists(st.floats(-2.5, 2.5), min_size=5, max_size=5),
    st.lists(st.floats(-0.6, 0.6), min_size=2, max_size=2),
)
def test_a_link_swinging_through_a_disk_while_the_tip_goes_out_and_back_between_two_samples_is_a_collision(
    links: list[float], start: list[float], far: list[float]
) -> None:
    """Aliasing (issue 35): the tip goes out and back inside one sample interval, so the two samples
    are the same configuration while an inner link swings out; a disk on that link's farthest
    excursion (from a fine plan of the same task) is touched by the plan, so the coarse plan is never
    acceptable. `far`: the far point, from the start's tip."""
    chain = Chain(np.array(links))
    theta0 = np.array(start[: chain.n])
    tip = chain.joint_positions(theta0)[-1]
    far_point = tip + np.array(far)
    if np.linalg.norm(far) < 0.05:
        event("no excursion")
        return
    try:
        fine = plan(_out_and_back(chain, theta0, far_point, 200.0))
    except PlanningError:
        event("no plan")
        return
    if fine.status != "completed" or fine.violations:
        event("the fine plan stops or breaks a requirement")
        return
    k, link, moved = _farthest_link_middle(chain.joint_positions(fine.theta))
    radius = 0.02
    if moved < 4 * radius:
        event("no link swings out")
        return
    middle = 0.5 * (chain.joint_positions(fine.theta[k])[link] + chain.joint_positions(fine.theta[k])[link + 1])
    try:
        coarse = plan(_out_and_back(chain, theta0, far_point, 1.0, (Disk("post", middle, radius),)))
    except PlanningError:
        event("no coarse plan")
        return
    event("checked")
    assert coarse.t.tolist() == [0.0, 1.0]
    assert not coarse.acceptable, (links, start, far, [a.min_clearance for a in coarse.approaches])
    assert any(v.kind == "collision" for v in coarse.violations)


FOUND = Path(__file__).resolve().parents[1] / "found_tasks"


def _found(name: str) -> tuple[str, int]:
    return (FOUND / name).read_text(), 7


# found by this test on the code before speed_gain (seven-joint chains, a prismatic joint in b and c)
@pytest.mark.slow
@example(drawn=_found("alias_urdf_a.urdf"), seed=0, offset=[0.0, 0.0, -0.23002514575881114])
@example(drawn=_found("alias_urdf_b.urdf"), seed=0, offset=[0.0, 0.0, 0.25])
@example(drawn=_found("alias_urdf_c.urdf"), seed=0, offset=[0.25, 0.0, 0.0])
@settings(max_examples=examples(4, 20), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    drawn=random_urdfs(),
    seed=st.integers(0, 2**32 - 1),
    offset=st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3),
)
def test_a_urdf_link_swinging_through_a_sphere_while_the_tip_goes_out_and_back_is_a_collision(
    tmp_path_factory: pytest.TempPathFactory, drawn: tuple[str, int], seed: int, offset: list[float]
) -> None:
    """The aliasing case on random URDF chains (prismatic joints among them), through real task
    files: the tip out and back in one second, joint centering resolving the spare freedoms, a
    sphere on the link middle the fine plan (200 samples/s) swings farthest; at one sample a second
    (its two samples the same configuration) the plan is never acceptable."""
    import yaml

    from xjac.task.entry import load_task

    text, moving = drawn
    if moving < 4:
        event("no spare freedom")
        return
    folder = tmp_path_factory.mktemp("alias")
    (folder / "random.urdf").write_text(text)
    arm = read_urdf(folder / "random.urdf", "tip")
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(arm.limits[:, 0]), arm.limits[:, 0], -np.pi)
    high = np.where(np.isfinite(arm.limits[:, 1]), arm.limits[:, 1], np.pi)
    guess = rng.uniform(0.8 * low, 0.8 * high)
    near = [float(v) for v in arm.chain.task_value(guess)]
    far = [a + b for a, b in zip(near, offset, strict=True)]

    def task(rate: float, sphere: np.ndarray | None = None) -> Problem:
        data = {
            "name": "alias",
            "mechanism": {"urdf": "random.urdf", "tip": "tip"},
            "path": {
                "frame": "position",
                "start": near,
                "profile": "min_jerk",
                "segments": [{"line": {"to": far}, "duration": 0.5}, {"line": {"to": near}, "duration": 0.5}],
            },
            "initial": {"auto": True, "guess": [float(v) for v in guess]},
            "redundancy": {
                "constraints": {"c": {"optimal": {"criterion": {"joint_centering": {}}, "goal": "minimize"}}}
            },
            "settings": {"rate": rate, "on_singularity": "stop"},
        }
        if sphere is not None:
            data["obstacles"] = [{"name": "ball", "sphere": {"center": [float(c) for c in sphere], "radius": 0.01}}]
        (folder / "task.yaml").write_text(yaml.safe_dump(data))
        return load_task(folder / "task.yaml").problem

    try:
        fine = plan(task(200.0))
    except (PlanningError, InputError):
        event("no plan")
        return
    if fine.status != "completed" or fine.violations:
        event("the fine plan stops or breaks a requirement")
        return
    points = arm.chain.joint_positions(fine.theta)
    k, link, moved = _farthest_link_middle(points)
    if moved < 0.04:
        event("no link swings out")
        return
    try:
        coarse = plan(task(1.0, 0.5 * (points[k, link] + points[k, link + 1])))
    except (PlanningError, InputError):
        event("no coarse plan")
        return
    event("checked")
    assert coarse.t.tolist() == [0.0, 1.0]
    assert not coarse.acceptable, (text, seed, offset)


def _line_past(chain: Chain, start: np.ndarray, far: np.ndarray, rate: float, disks: tuple[Disk, ...] = ()) -> Problem:
    """The tip on a line from where `start` puts it to `far` in one second, sin2 maximized, folds
    passed (on_singularity: continue)."""
    near = chain.joint_positions(start)[-1]
    path = TipPath((PathSegment(Line(near, far), 0.0, 1.0, "min_jerk"),))
    return _sin2("line_past", chain, path, start, rate, "continue", disks)


FOLD_PASSED = (
    [1.048147351198015, 0.35644613031369143, 1.0429390320542002, 0.44805653982669114, 0.6376322968469776],
    [-0.9163091672151786, 0.9566851763887065, -1.6071406091281404, -0.5187191889150677, -2.470877024460095],
    [0.5913633663610274, -1.263701974443697],
    Disk("post", np.array([0.4510759729865599, -1.052187077201294]), 0.03),
)


@pytest.mark.parametrize("rate", [2.0, 10.0])
def test_inside_a_passage_the_interval_is_its_chord_not_another_sheet(rate: float) -> None:
    """Found by a hunt for false alarms: a five-link arm passes a fold at 0.3838 s and walks its
    self-motion to another sheet; a post 1 cm from every sample of the fine plan (400 samples/s). A
    middle found by Newton onto G = 0 inside the passage was another sheet's, 0.70 deep in the post:
    'collision between samples' at every rate. Inside a passage the plan is its samples' chord."""
    links, start, far, post = FOLD_PASSED
    chain = Chain(np.array(links))
    fine = plan(_line_past(chain, np.array(start), np.array(far), 400.0))
    assert [e.KIND for e in fine.events if e.KIND == "passage"] == ["passage"]
    assert float(clearances(chain, fine.theta, (post,)).min()) > 0.01
    coarse = plan(_line_past(chain, np.array(start), np.array(far), rate, (post,)))
    passage = next(e for e in coarse.events if e.KIND == "passage")
    assert passage.start < 0.5 < passage.end  # the interval after the sample at 0.5 s lies in it
    assert not [v for v in coarse.violations if v.kind == "collision"], [v.message for v in coarse.violations]


@pytest.mark.slow
@settings(max_examples=examples(20, 80), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    links=st.lists(st.floats(0.3, 1.2), min_size=3, max_size=5),
    start=st.lists(st.floats(-2.5, 2.5), min_size=5, max_size=5),
    far=st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2),
    time=st.floats(0.0, 1.0),
    link=st.integers(0, 4),
    gap=st.floats(0.003, 0.02),
    rate=st.sampled_from([2.0, 5.0, 10.0]),
    pointing=st.floats(0.0, 2 * np.pi),
)
def test_no_false_collision_between_samples_where_the_dense_plan_is_clear(
    links: list[float],
    start: list[float],
    far: list[float],
    time: float,
    link: int,
    gap: float,
    rate: float,
    pointing: float,
) -> None:
    """No false alarm: the tip `far` from where it starts; a disk beside the plan's path (a link's middle at a random time, moved `gap`
    clear of it), which the plan at 400 samples/s keeps clear at its samples and between them; the
    same plan at a few samples a second (the same trajectory at the samples they share) reports no
    collision either. Folds are passed, so the passages' intervals are drawn too."""
    chain = Chain(np.array(links))
    theta0 = np.array(start[: chain.n])
    end = chain.joint_positions(theta0)[-1] + np.array(far)
    if np.linalg.norm(end) > 0.99 * chain.reach:
        event("the end is out of reach")
        return
    try:
        fine = plan(_line_past(chain, theta0, end, 400.0))
    except PlanningError:
        event("no plan")
        return
    k, j = int(round(time * (fine.t.size - 1))), min(link, chain.n - 1)
    points = chain.joint_positions(fine.theta[k])
    post = Disk(
        "post", 0.5 * (points[j] + points[j + 1]) + (0.03 + gap) * np.array([np.cos(pointing), np.sin(pointing)]), 0.03
    )
    dense = plan(_line_past(chain, theta0, end, 400.0, (post,)))
    if [v for v in dense.violations if v.kind == "collision"]:
        event("the dense plan touches it")
        return
    coarse = plan(_line_past(chain, theta0, end, rate, (post,)))
    shared = np.searchsorted(dense.t, coarse.t)
    if (
        coarse.t.size != int(round(rate)) + 1
        or np.max(np.abs(coarse.theta - dense.theta[np.minimum(shared, dense.t.size - 1)])) > 1e-6
    ):
        event("another trajectory (a passage walked at another rate)")
        return
    event("checked")
    assert not [v for v in coarse.violations if v.kind == "collision"], [v.message for v in coarse.violations]
