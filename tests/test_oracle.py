"""xjac plan against the independent reference planner (tests/reference.py) on random tasks:
equal trajectories until the first hit, the same first hit (time to 1e-6 s, kind), and no hit
the reference does not see. ORACLE_EXAMPLES (environment) sets how many random tasks run."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from typer.testing import CliRunner

from cli.main import app
from tests.conftest import examples
from tests.reference import ReferenceGaveUp, ReferenceTask, run_reference
from tests.test_hunt import watchdog

runner = CliRunner()
pytestmark = pytest.mark.slow  # a property family: `pytest -m "not slow"` leaves it out


EXAMPLES = int(os.environ.get("ORACLE_EXAMPLES", str(examples(3, 12))))


def _line(start: list[float], end: list[float], duration: float) -> tuple[Any, Any]:
    a, b = np.array(start), np.array(end)
    return (lambda t: a + (t / duration) * (b - a)), (lambda t: (b - a) / duration)


def _arc(start: list[float], angle: float, duration: float) -> tuple[Any, Any]:
    a = np.array(start)

    def point(t: float) -> np.ndarray:
        s = angle * t / duration
        return np.array([math.cos(s) * a[0] - math.sin(s) * a[1], math.sin(s) * a[0] + math.cos(s) * a[1]])

    def velocity(t: float) -> np.ndarray:
        p = point(t)
        return (angle / duration) * np.array([-p[1], p[0]])

    return point, velocity


def one_segment_task(
    name: str,
    links: list[float],
    start: list[float],
    segment: dict[str, Any],
    constraint: dict[str, Any],
    settings: dict[str, Any],
    initial: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A task file (as data) with one segment of 2 s at a linear profile."""
    return {
        "name": name,
        "mechanism": {"links": links},
        "path": {"start": start, "profile": "linear", "segments": [{**segment, "duration": 2.0}]},
        "initial": initial or {"auto": True},
        "redundancy": {"constraints": {"c": constraint}},
        "settings": settings,
    }


def planned(tmp_path: Path, task: dict[str, Any]) -> tuple[int, dict[str, Any], np.ndarray, np.ndarray]:
    path = tmp_path / "oracle.yaml"
    path.write_text(yaml.safe_dump(task, sort_keys=False))
    out = tmp_path / "oracle.mcap"
    result = runner.invoke(app, ["plan", str(path), "-o", str(out), "--json"])
    assert "Traceback" not in result.output, result.output
    if result.exit_code == 4:
        return 4, {}, np.zeros(0), np.zeros((0, 0))
    report = json.loads(result.stdout)
    t, theta = [], []
    with open(out, "rb") as stream:  # the log, read with the mcap library itself
        for _, _channel, message in make_reader(stream).iter_messages(topics=["/joint_states"]):
            t.append(message.log_time * 1e-9)
            theta.append([joint["position"] for joint in json.loads(message.data)["joints"]])
    return result.exit_code, report, np.array(t), np.array(theta)


#: right-hand sides the reference may take on a random draw (next to a singularity it crawls for
#: minutes); the designed cases below take what they need
DRAWN_BUDGET = 100_000


def compare(tmp_path: Path, task: dict[str, Any], point: Any, velocity: Any, budget: int | None = None) -> str:
    code, report, t, theta = planned(tmp_path, task)
    if code == 4:
        return "invalid"
    reference = ReferenceTask(
        np.array(task["mechanism"]["links"]),
        next(iter(task["redundancy"]["constraints"].values())),
        point,
        velocity,
        task["path"]["segments"][0]["duration"],
        obstacles={o["name"]: o["center"] for o in task.get("obstacles", [])},
        # next to a post G bends sharply: differences of step 1e-3 put a fold 1e-5 s late (found by
        # the clearance draws; 1e-4 agrees with xjac to 1e-9 s, 3e-5 to 3e-12 s)
        step=1e-4 if task.get("obstacles") else 1e-3,
    )
    from tests.reference import sigma_min_J

    if sigma_min_J(reference.links, np.array(report["start"])) < 10 * reference.threshold:
        return "singular start"  # a start at a singularity is not what this compares
    try:
        ref = run_reference(reference, np.array(report["start"]), t, *(() if budget is None else (budget,)))
    except ReferenceGaveUp:
        return "reference gave up"  # counted by hypothesis' statistics; nothing to compare
    if not np.all(np.isfinite(ref.theta)):
        return "reference not finite"
    hits = report["singularities"]
    if ref.hit_time is None:
        assert not hits, f"xjac reports a hit the reference does not see: {hits[0]['message'] if hits else ''}{hits}"
    else:
        assert hits, f"the reference finds a {ref.hit_kind} hit at t = {ref.hit_time:.9f} s that xjac misses"
        assert abs(hits[0]["time"] - ref.hit_time) < 1e-6, (hits[0]["time"], ref.hit_time)
        assert hits[0]["kind"] == ref.hit_kind
        if ref.hit_time < reference.duration - 1e-3:  # at the path's very end no shape is observable
            assert hits[0]["shape"] == ref.hit_shape, (hits[0]["shape"], ref.hit_shape)
    upto = min(len(ref.t), len(t))
    margin = ref.t < (ref.hit_time - 0.05 if ref.hit_time is not None else np.inf)
    upto = min(upto, int(np.sum(margin)))
    if upto:
        np.testing.assert_allclose(theta[:upto], ref.theta[:upto], atol=1e-7)
    return "hit" if ref.hit_time is not None else "clear"


@st.composite
def oracle_tasks(draw: st.DrawFn, only: str | None = None) -> tuple[dict[str, Any], Any, Any]:
    n = draw(st.integers(3, 6) if only is None else st.integers(4, 6))
    links = [round(draw(st.floats(0.3, 1.5)), 3) for _ in range(n)]
    reach = sum(links)
    core = max(0.0, 2 * max(links) - reach)
    r0 = draw(st.floats(core + 0.15 * (reach - core), reach - 0.1 * (reach - core)))
    a0 = draw(st.floats(-math.pi, math.pi))
    start = [r0 * math.cos(a0), r0 * math.sin(a0)]
    duration = 2.0
    # clearance and sum draws go to the edge of the workspace too (a kinematic singularity: the
    # audit's n = 4 crossing typed algorithmic came from one, its n = 6 branch jump from next to one)
    edge = 0.1 if only is None else draw(st.sampled_from([0.1, 0.01, 0.0]))
    if draw(st.booleans()):
        r1 = draw(st.floats(core + 0.15 * (reach - core), reach - edge * (reach - core)))
        a1 = a0 + draw(st.floats(-1.5, 1.5))
        end = [r1 * math.cos(a1), r1 * math.sin(a1)]
        segment: dict[str, Any] = {"line": {"to": end}, "duration": duration}
        point, velocity = _line(start, end, duration)
    else:
        angle = draw(st.floats(0.2, 2.5)) * draw(st.sampled_from([-1.0, 1.0]))
        segment = {"arc": {"center": [0.0, 0.0], "angle": angle}, "duration": duration}
        point, velocity = _arc(start, angle, duration)
    kinds = (
        ["joint_equality", "tip_normal_through", "sin2", "manipulability", "centering", "sum"]
        if n == 3
        else ["stack", "sin2", "manipulability", "centering", "sum"]
    )
    kind = only or draw(st.sampled_from(kinds))
    if kind == "joint_equality":
        constraint: dict[str, Any] = {"joint_equality": {"joints": [2, 3]}}
    elif kind == "tip_normal_through":
        constraint = {"tip_normal_through": {"point": [reach * 0.9, 0.0]}}
    elif kind == "stack":
        constraint = {"stack": [{"joint_equality": {"joints": [k + 2, k + 3]}} for k in range(n - 2)]}
    elif kind == "sum":  # a weighted sum of criteria (the audit's n = 6 branch jump had one)
        center = [round(draw(st.floats(-1, 1)), 3) for _ in range(n)]
        terms = [
            {"weight": round(draw(st.floats(0.2, 1.0)), 3), "sin2": {}},
            {"weight": round(draw(st.floats(0.05, 0.5)), 3), "joint_centering": {"center": center, "width": [1.0] * n}},
        ]
        constraint = {"optimal": {"criterion": {"sum": terms}, "goal": "minimize"}}
    elif kind == "clearance":  # a post near the arm, every link kept from it
        r = draw(st.floats(0.2, 0.9)) * reach
        b = a0 + draw(st.floats(-1.0, 1.0))
        obstacle = {"name": "post", "center": [round(r * math.cos(b), 3), round(r * math.sin(b), 3)], "radius": 0.05}
        clearance = {"obstacle_clearance": {"obstacle": "post", "links": list(range(1, n + 1))}}
        constraint = {"optimal": {"criterion": clearance, "goal": "maximize"}}
    elif kind == "centering":
        center = [round(draw(st.floats(-1, 1)), 3) for _ in range(n)]
        constraint = {
            "optimal": {"criterion": {"joint_centering": {"center": center, "width": [1.0] * n}}, "goal": "minimize"}
        }
    else:
        constraint = {"optimal": {"criterion": {kind: {}}}}
    task = {
        "name": "oracle",
        "mechanism": {"links": links},
        "path": {"start": start, "profile": "linear", "segments": [segment]},
        "initial": {"auto": True},
        "redundancy": {"constraints": {"c": constraint}},
        "settings": {"rate": 25, "on_singularity": "stop"},
    }
    if kind == "clearance":
        task["obstacles"] = [obstacle]
    if only is not None:  # passed hits too: the audit's crossing typed algorithmic was one passed
        task["settings"]["on_singularity"] = draw(st.sampled_from(["stop", "continue"]))
    return task, point, velocity


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(case=oracle_tasks())
def test_xjac_matches_an_independent_reference_on_random_tasks(tmp_path: Path, case: Any) -> None:
    task, point, velocity = case
    constraint = task["redundancy"]["constraints"]["c"]
    event(
        f"n = {len(task['mechanism']['links'])}, {next(iter(constraint.get('optimal', {}).get('criterion', constraint)))}"
    )
    event(compare(tmp_path, task, point, velocity, DRAWN_BUDGET))


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(case=oracle_tasks("sum"))
def test_sums_of_criteria_on_four_to_six_links_match_the_reference(tmp_path: Path, case: Any) -> None:
    """The audit's branch jump came from n = 6 with a sum of criteria and `stop`: the draws above
    rarely hold one, so these hold nothing else (sin2 plus centering, weights drawn, n = 4 to 6)."""
    task, point, velocity = case
    event(f"n = {len(task['mechanism']['links'])}")
    event(compare(tmp_path, task, point, velocity, DRAWN_BUDGET))


@settings(
    max_examples=max(2, EXAMPLES // 3),  # the reference's clearance costs 10 s to 2 min an example
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(case=oracle_tasks("clearance"))
def test_obstacle_clearance_on_four_to_six_links_matches_the_reference(tmp_path: Path, case: Any) -> None:
    """Obstacle clearance (every link kept from a post), n = 4 to 6, paths that may run to the
    edge of the workspace (a kinematic singularity): the reference computes the criterion from
    its definition, and the first hit, its kind and the trajectory before it must agree."""
    task, point, velocity = case
    event(f"n = {len(task['mechanism']['links'])}")
    event(compare(tmp_path, task, point, velocity, DRAWN_BUDGET))


def test_obstacle_clearance_with_the_tip_at_the_post_matches_the_reference(tmp_path: Path) -> None:
    """Found by the property test above: the tip starts 2 mm outside a post of radius 0.05, where
    the clearance criterion's derivatives grow as inverse powers of the distance. The reference's
    differences (step 1e-3) put G = 0 1.1e-6 rad off there; its clearance gradient is now written
    out, and the two agree to 1e-7 rad along the arc."""
    task = one_segment_task(
        "at_post",
        [0.926, 1.251, 0.737, 1.376],
        [1.4999661704647185, 0.010074098540683222],
        {"arc": {"center": [0.0, 0.0], "angle": -0.25}},
        {
            "optimal": {
                "criterion": {"obstacle_clearance": {"obstacle": "post", "links": [1, 2, 3, 4]}},
                "goal": "maximize",
            }
        },
        {"rate": 25, "on_singularity": "stop"},
    )
    task["obstacles"] = [{"name": "post", "center": [1.552, 0.01], "radius": 0.05}]
    point, velocity = _arc(task["path"]["start"], -0.25, 2.0)
    assert compare(tmp_path, task, point, velocity) == "clear"


def test_a_fold_with_a_link_through_the_post_is_timed_as_the_reference_times_it(tmp_path: Path) -> None:
    """Found by the clearance draws: five links, a link 7 mm from the post's centre (a collision)
    and an algorithmic fold at t = 0.2173538 s. The reference put it 1e-5 s later, its J_e being
    differences of step 1e-3 of a G that bends sharply there; at step 1e-4 they agree."""
    task = one_segment_task(
        "through_post",
        [1.059, 0.483, 1.418, 0.525, 0.707],
        [1.6288, 0.0],
        {"line": {"to": [0.40501352097736243, -1.2584355453349865]}},
        {
            "optimal": {
                "criterion": {"obstacle_clearance": {"obstacle": "post", "links": [1, 2, 3, 4, 5]}},
                "goal": "maximize",
            }
        },
        {"rate": 25, "on_singularity": "continue"},
    )
    task["obstacles"] = [{"name": "post", "center": [1.477, 0.0], "radius": 0.05}]
    point, velocity = _line([1.6288, 0.0], [0.40501352097736243, -1.2584355453349865], 2.0)
    assert compare(tmp_path, task, point, velocity) == "hit"


DESIGNED = {
    "closed_chain_line": (
        {
            "mechanism": {"links": [1.0, 1.0, 1.0]},
            "start": [0.5, 0.5],
            "to": [-0.5, -0.5],
            "constraint": {"joint_equality": {"joints": [2, 3]}},
        }
    ),
}


@pytest.mark.parametrize("xbar", [2.2, 2.5, 2.8])
def test_example_3_2_folds_agree_with_the_reference(tmp_path: Path, xbar: float) -> None:
    start, end = [1.6, -1.0], [1.6, 1.0]
    task = one_segment_task(
        "ex32",
        [1.0, 1.0, 1.0],
        start,
        {"line": {"to": end}},
        {"tip_normal_through": {"point": [xbar, 0.0]}},
        {"rate": 50, "on_singularity": "stop"},
        {"auto": True, "guess": [0.72, -2.19, 0.73]},
    )
    point, velocity = _line(start, end, 2.0)
    assert compare(tmp_path, task, point, velocity) in ("hit", "clear")


def test_the_closed_chain_crossing_on_an_arc_agrees_with_the_reference(tmp_path: Path) -> None:
    # theta2 = theta3 with unit links: the tip crosses the base; on an arc through it too
    start = [0.6, 0.0]
    task = one_segment_task(
        "arc_base",
        [1.0, 1.0, 1.0],
        start,
        {"arc": {"center": [0.3, 0.0], "angle": math.pi}},
        {"joint_equality": {"joints": [2, 3]}},
        {"rate": 50, "on_singularity": "stop"},
    )
    c, r = np.array([0.3, 0.0]), np.array(start) - np.array([0.3, 0.0])

    def point(t: float) -> np.ndarray:
        s = math.pi * t / 2.0
        return c + np.array([math.cos(s) * r[0] - math.sin(s) * r[1], math.sin(s) * r[0] + math.cos(s) * r[1]])

    def velocity(t: float) -> np.ndarray:
        p = point(t) - c
        return (math.pi / 2.0) * np.array([-p[1], p[0]])

    assert compare(tmp_path, task, point, velocity) == "hit"


@pytest.mark.parametrize(
    "constraint",
    [
        {"optimal": {"criterion": {"sin2": {}}}},
        {"optimal": {"criterion": {"manipulability": {}}}},
    ],
    ids=["sin2", "manipulability"],
)
@pytest.mark.parametrize("rate", [25, 100])
def test_a_path_tangent_to_the_inner_boundary_meets_the_folded_arm_at_its_tangent_point(
    tmp_path: Path, constraint: dict[str, Any], rate: int
) -> None:
    """Links (2, 0.5, 0.5): the workspace's inner circle has radius 1, reached only by the folded arm
    (link 1 out, links 2 and 3 back along it: J has rank 1). The line x = 1 touches it at t = 1 s.
    (The reference integrator cannot cross this touch, so the exact answer is the check.)"""
    task = one_segment_task(
        "core_tangent",
        [2.0, 0.5, 0.5],
        [1.0, -0.6],
        {"line": {"to": [1.0, 0.6]}},
        constraint,
        {"rate": rate, "on_singularity": "continue"},
    )
    code, report, _, _ = planned(tmp_path, task)
    assert code in (0, 3), report
    hits = report["singularities"]
    assert hits and hits[0]["kind"] == "kinematic"
    assert abs(hits[0]["time"] - 1.0) < 1e-6, hits[0]["time"]
    np.testing.assert_allclose(hits[0]["tip"], [1.0, 0.0], atol=1e-6)
    assert all(abs(h["time"] - 1.0) < 1e-6 for h in hits), "no hit elsewhere on this path"


@pytest.mark.parametrize(
    ("links", "constraint"),
    [
        ([1.0, 1.0, 1.0], {"joint_equality": {"joints": [2, 3]}}),
        ([1.0, 1.0, 1.0], {"optimal": {"criterion": {"sin2": {}}}}),
        ([0.75, 0.75, 0.75, 0.75], {"optimal": {"criterion": {"manipulability": {}}}}),
    ],
    ids=["joint_equality", "sin2", "manipulability-n4"],
)
def test_an_arc_tangent_to_the_outer_reach_meets_the_stretched_arm_once(
    tmp_path: Path, links: list[float], constraint: dict[str, Any]
) -> None:
    """The arc about (0.5, 0) of radius 2.5 touches the reach circle (radius 3) at (3, 0) at t = 1 s,
    where only the stretched arm puts the tip: one kinematic hit there, with every constraint kind
    (sin2 and manipulability used to miss it: det J_e only touches zero there)."""
    task = one_segment_task(
        "outer_tangent",
        links,
        [0.5, -2.5],
        {"arc": {"center": [0.5, 0.0], "angle": math.pi}},
        constraint,
        {"rate": 50, "on_singularity": "continue"},
    )
    code, report, _, _ = planned(tmp_path, task)
    assert code in (0, 3), report
    [hit] = report["singularities"]
    assert hit["kind"] == "kinematic" and abs(hit["time"] - 1.0) < 1e-6, hit
    np.testing.assert_allclose(hit["tip"], [3.0, 0.0], atol=1e-6)


def test_a_line_through_the_folded_unit_three_bar_is_a_kinematic_fold_at_t_1(tmp_path: Path) -> None:
    """Unit links, sin2: on the sheet theta2 = theta3 the tip stays within radius 1, reached only by
    the folded arm (theta2 = theta3 = pi) at (1, 0), which the line crosses at t = 1 s. The branch
    turns back there with det J_e only touching zero: it used to be missed (three false folds at
    t = 0, the tip at the base) or, with continue, to go back and forth until interrupted."""
    task = one_segment_task(
        "folded",
        [1.0, 1.0, 1.0],
        [0.6, -0.6],
        {"line": {"to": [1.4, 0.6]}},
        {"optimal": {"criterion": {"sin2": {}}}},
        {"rate": 100, "on_singularity": "stop"},
        {"auto": True, "guess": [-1.2, 2.5, 2.5]},
    )
    for policy in ("stop", "continue"):
        task["settings"]["on_singularity"] = policy
        with watchdog(60):
            code, report, _, _ = planned(tmp_path, task)
        assert code in (0, 3)
        first = report["singularities"][0]
        assert (first["kind"], first["shape"]) == ("kinematic", "fold")
        assert abs(first["time"] - 1.0) < 1e-6
        np.testing.assert_allclose(first["tip"], [1.0, 0.0], atol=1e-6)
        assert "lost" not in [e["kind"] for e in report["events"]]
