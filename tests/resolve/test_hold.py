"""settings.on_joint_limit: hold (issue 38): joints held inside their limits by Section 4's switching.

The shipped tasks through the installed console script (planar three-bar and Panda: exit 3 with
`continue`, exit 0 with `hold`, and `analyze` of the log agreeing); Pinocchio puts every Panda
sample at its path pose with every joint inside the URDF's limits; at every hold and release both
constraints hold (so the joints are continuous), the held joint sits at its value on every held
sample, and where more than one freedom is spare the others keep optimizing (the reduced
gradient, by central differences and an SVD null space written here, vanishes); random planar
chains and lines (hypothesis) never put a sample outside the limits without saying so; hostile
settings are one line, exit 4.
"""

from __future__ import annotations

import functools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import null_space

import xjac
from tests.conftest import TASKS, central_difference, run_xjac
from xjac.errors import ModelError
from xjac.events import Switch
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.kinematics.spatial import rotation_matrix
from xjac.paths import Line, PathSegment, TipPath
from xjac.problem import Initial, Problem, Settings
from xjac.redundancy.constraints import JointEquality, Optimal, Stack
from xjac.redundancy.criteria import Manipulability, Sin2
from xjac.redundancy.holds import hold_named, holds_for
from xjac.task.entry import load_task


def _variant(tmp_path: Path, task: str, **changes: object) -> Path:
    """The shipped task with its settings changed, written beside its URDF's absolute path."""
    data = yaml.safe_load((TASKS / task).read_text())
    data["settings"] = {**data.get("settings", {}), **changes}
    if "urdf" in data["mechanism"]:
        data["mechanism"]["urdf"] = str((TASKS / data["mechanism"]["urdf"]).resolve())
    path = tmp_path / task
    path.write_text(yaml.safe_dump(data))
    return path


def _switches(run: xjac.Run) -> list[Switch]:
    return [e for e in run.events if isinstance(e, Switch)]


def _check_holds(problem: Problem, run: xjac.Run) -> int:
    """Every hold and release is taken where both constraints hold with the tip on its path, and
    the held joint sits at its value on its samples. Returns the holds checked."""
    names = run.constraint_names
    count = 0
    for switch in _switches(run):
        assert switch.transition in ("hold", "release"), switch.message
        assert switch.residual_from <= problem.settings.tolerance and switch.residual_to <= problem.settings.tolerance
        tip = Kinematics(problem.chain, np.array(switch.joints)[None, :]).tip[0]
        target = problem.path.reference(np.array([switch.time]))[0][0]
        assert problem.chain.task_error(tip, target) <= 1e-9 * problem.chain.reach  # on the path there
        count += switch.transition == "hold"
    for code, name in enumerate(names):
        hold = hold_named(problem.holds, name)  # at-value holds (`NAME@VALUE`) too
        if hold is None:
            continue
        rows = run.constraint == code
        np.testing.assert_allclose(run.theta[rows, hold.joint - 1], hold.value, atol=1e-9)
    return count


def test_the_planar_hold_keeps_joint_3_inside_where_continue_leaves_it(tmp_path: Path) -> None:
    left = run_xjac(
        "plan", str(_variant(tmp_path, "pick_and_place_hold.yaml", on_joint_limit="continue")), "-o", str(tmp_path / "a.mcap"), "--json"
    )  # fmt: skip
    assert left.returncode == 3, left.stderr
    assert any(v["kind"] == "joint_limit" for v in json.loads(left.stdout)["violations"])
    log = tmp_path / "held.mcap"
    held = run_xjac("plan", str(TASKS / "pick_and_place_hold.yaml"), "-o", str(log), "--json")
    assert held.returncode == 0, held.stderr
    report = json.loads(held.stdout)
    assert [s["transition"] for s in report["switches"]] == ["hold", "release", "hold", "release"]
    assert report["violations"] == []
    analyzed = run_xjac("analyze", str(log), "--json")
    assert analyzed.returncode == 0, analyzed.stderr
    assert json.loads(analyzed.stdout)["verdict"] == "ok"
    problem = load_task(TASKS / "pick_and_place_hold.yaml").problem
    run = xjac.plan(problem)
    assert problem.joint_limits is not None
    assert np.all(run.theta <= problem.joint_limits[:, 1]) and np.all(run.theta >= problem.joint_limits[:, 0])
    assert _check_holds(problem, run) == 2


def test_the_panda_hold_by_pinocchio(tmp_path: Path) -> None:
    left = run_xjac(
        "plan", str(_variant(tmp_path, "panda_hold.yaml", on_joint_limit="continue")), "-o", str(tmp_path / "a.mcap")
    )
    assert left.returncode == 3 and "joint 7 (panda_joint7) leaves its limits" in left.stderr
    problem = load_task(TASKS / "panda_hold.yaml").problem
    run = xjac.plan(problem)
    assert run.acceptable and [s.transition for s in _switches(run)] == ["hold", "release"]
    assert _check_holds(problem, run) == 1
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "panda.urdf"))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp")
    q = np.zeros(model.nq)
    for theta, x in zip(run.theta, run.target, strict=True):
        q[:7] = theta
        pin.framesForwardKinematics(model, data, q)
        goal = pin.SE3(rotation_matrix(x[3:]), x[:3])
        assert np.max(np.abs(pin.log6(goal.actInv(data.oMf[frame])).vector)) < 1e-10
        assert np.all(theta >= model.lowerPositionLimit[:7]) and np.all(theta <= model.upperPositionLimit[:7])
    # released where the optimum holds again: G of manipulability is zero at the release's joints
    release = _switches(run)[-1]
    kin = Kinematics(problem.chain, np.array(release.joints)[None, :])
    assert abs(float(problem.constraints["manip"].value(kin)[0, 0])) < 1e-9
    assert abs(release.joints[6] - (model.upperPositionLimit[6] - problem.settings.hold_margin)) < 1e-9


def _four_link(limits: np.ndarray, start: np.ndarray, end: np.ndarray, rate: float = 100.0) -> Problem:
    chain = Chain(np.array([1.0, 0.8, 0.6, 0.4]))
    path = TipPath((PathSegment(Line(start, end), 0.0, 2.0),))
    return Problem(
        "four",
        chain,
        path,
        {"manip": Optimal(Manipulability(), "maximize")},
        "manip",
        initial=Initial(guess=np.array([0.3, 0.6, 0.6, 0.6])),
        settings=Settings(rate=rate, on_joint_limit="hold"),
        joint_limits=limits,
    )


def test_with_two_spare_freedoms_the_others_keep_optimizing() -> None:
    # left to itself the optimum takes joint 3 from 1.05 to 1.40 rad: held at 1.27 and released
    limits = np.array([[-3.0, 3.0], [-3.0, 3.0], [0.99, 1.29], [-3.0, 3.0]])
    problem = _four_link(limits, np.array([1.6, 1.2]), np.array([0.5, -1.5]))
    run = xjac.plan(problem)
    assert run.acceptable and [s.transition for s in _switches(run)] == ["hold", "release"]
    assert _check_holds(problem, run) == 1
    assert np.all(run.theta[:, 2] <= 1.29) and np.all(run.theta[:, 2] >= 0.99)
    criterion = Manipulability()
    checked = 0
    for code, name in enumerate(run.constraint_names):
        hold = problem.holds.get(name)
        if hold is None:
            continue
        keep = [k for k in range(4) if k != hold.joint - 1]
        for theta in run.theta[run.constraint == code][::5]:
            gradient = central_difference(lambda t: criterion.value(Kinematics(problem.chain, t)), theta, 1e-6)
            J = Kinematics(problem.chain, theta).J[:, keep]
            reduced = null_space(J).T @ gradient[keep]  # the self-motions left with the joint held
            assert np.max(np.abs(reduced)) < 1e-7
            checked += 1
    assert checked >= 3


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.floats(0.5, 1.5), min_size=3, max_size=3),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
    st.floats(0.6, 1.6),
    st.integers(1, 3),
)
def test_random_three_bars_never_leave_their_limits_unsaid(
    links: list[float], dx: float, dy: float, width: float, joint: int
) -> None:
    chain = Chain(np.array(links))
    start = np.array([0.75, 0.35]) * float(np.sum(links))
    end = start + np.array([dx, dy]) * 0.5 * float(np.sum(links)) - np.array([1.0, 1.0]) * 0.3 * float(np.sum(links))
    limits = np.array([[-np.pi, np.pi]] * 3)
    limits[joint - 1] = [-width, width]
    path = TipPath((PathSegment(Line(start, end), 0.0, 1.5),))
    problem = Problem(
        "random",
        chain,
        path,
        {"manip": Optimal(Sin2(), "maximize")},
        "manip",
        initial=Initial(),
        settings=Settings(rate=60, on_joint_limit="hold", on_singularity="stop"),
        joint_limits=limits,
    )
    try:
        run = xjac.plan(problem)
    except xjac.PlanningError:
        return  # no start inside the reach: refused, as plan refuses it
    outside = np.any((run.theta < limits[:, 0] - 1e-12) | (run.theta > limits[:, 1] + 1e-12), axis=1)
    if np.any(outside):
        assert any(v.kind == "joint_limit" for v in run.violations) and not run.acceptable
    event(f"holds taken: {min(_check_holds(problem, run), 2)}")


def test_hostile_hold_settings_are_one_line(tmp_path: Path) -> None:
    margin = run_xjac(
        "plan", str(_variant(tmp_path, "pick_and_place_hold.yaml", hold_margin=2.0)), "-o", str(tmp_path / "x.mcap")
    )
    assert margin.returncode == 4 and len(margin.stderr.strip().splitlines()) == 1
    assert "settings.hold_margin: 2 leaves no room inside joint 3's limits" in margin.stderr
    assert not (tmp_path / "x.mcap").exists()
    data = yaml.safe_load((TASKS / "pick_and_place_hold.yaml").read_text())
    data["redundancy"]["method"] = "pseudoinverse"
    path = tmp_path / "pinv.yaml"
    path.write_text(yaml.safe_dump(data))
    pinv = run_xjac("plan", str(path), "-o", str(tmp_path / "y.mcap"), "--json")
    assert pinv.returncode == 3, pinv.stderr  # no constraint to switch: `hold` is `continue`, the limit left said
    assert any(v["kind"] == "joint_limit" for v in json.loads(pinv.stdout)["violations"])
    negative = run_xjac(
        "plan", str(_variant(tmp_path, "pick_and_place_hold.yaml", hold_margin=-1)), "-o", str(tmp_path / "z.mcap")
    )
    assert negative.returncode == 4 and "settings.hold_margin" in negative.stderr


def test_more_spare_freedoms_need_an_optimum_to_hold() -> None:
    chain = Chain(np.array([1.0, 0.8, 0.6, 0.4]))
    limits = np.array([[-1.0, 1.0]] * 4)
    stacked = {"two": Stack((JointEquality((1, 2)), JointEquality((3, 4))))}
    with pytest.raises(ModelError, match="hold needs constraint 'two' to be one criterion's optimum"):
        holds_for(chain, stacked, limits, 0.02, ("two",))
    assert holds_for(chain, stacked, limits, 0.02, ()) == {}  # never active: no holds, no refusal
    found = holds_for(chain, {"m": Optimal(Manipulability(), "maximize")}, limits, 0.02, ("m",))
    assert sorted(found) == sorted(f"m:hold:joint{k}:{side}" for k in range(1, 5) for side in ("upper", "lower"))
    assert all(c.size(chain) == 2 for _, c in found.values())


def test_a_problem_without_hold_has_no_holds() -> None:
    problem = load_task(TASKS / "pick_and_place_hold.yaml").problem
    assert problem.holds and all(":hold:" in name for name in problem.holds)
    plain = replace(
        problem,
        settings=replace(problem.settings, on_joint_limit="continue"),
        constraints={"manip": problem.constraints["manip"]},
    )
    assert plain.holds == {}


@functools.cache
def _panda_free() -> tuple[Problem, np.ndarray]:
    """The Panda task planned with `continue`: how far each joint goes when nothing holds it."""
    problem = load_task(TASKS / "panda_hold.yaml").problem
    free = replace(problem, settings=replace(problem.settings, on_joint_limit="continue"))
    return problem, xjac.plan(free).theta


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(1, 7), st.floats(0.2, 0.8), st.booleans())
@example(4, 0.5, True)  # held where [J; e_4] is nearly singular (below)
def test_random_panda_limits_inside_the_free_motion_never_leave_their_limits_unsaid(
    joint: int, cut: float, upper: bool
) -> None:
    # the Panda task with one joint's limit drawn inside the range the free optimum sweeps, so that
    # the branch reaches it: held there (one spare freedom), or the limit left and said
    problem, theta = _panda_free()
    assert problem.joint_limits is not None
    limits = problem.joint_limits.copy()
    low, high = float(theta[:, joint - 1].min()), float(theta[:, joint - 1].max())
    start = float(theta[0, joint - 1])
    if upper:
        limits[joint - 1, 1] = max(start + 0.05, high - cut * (high - start))
    else:
        limits[joint - 1, 0] = min(start - 0.05, low + cut * (start - low))
    problem = replace(problem, joint_limits=limits, initial=replace(problem.initial, joints=theta[0], guess=None))
    run = xjac.plan(problem)
    outside = np.any((run.theta < limits[:, 0] - 1e-12) | (run.theta > limits[:, 1] + 1e-12), axis=1)
    if np.any(outside):
        assert any(v.kind == "joint_limit" for v in run.violations) and not run.acceptable
    event(f"holds taken: {min(_check_holds(problem, run), 2)}")


def test_a_hold_taken_near_its_own_singularity_follows_the_held_branch() -> None:
    # Found by the test above: the Panda's joint 4 reaches a limit drawn at -2.2555 where the
    # self-motion barely turns it ([J; e_4] has sigma_min 7e-4): holding it swings joint 1 by
    # 1.3 rad within 14 ms, and the held branch folds at t = 1.3178 s (a stop, exit 3). The
    # samples are that branch, not a jump to another: DOP853 on [J; e_4] theta' = [x'; 0] from
    # the switch lands on the planned sample.
    problem, theta = _panda_free()
    assert problem.joint_limits is not None
    limits = problem.joint_limits.copy()
    limits[3, 1] = max(theta[0, 3] + 0.05, theta[:, 3].max() - 0.5 * (theta[:, 3].max() - theta[0, 3]))
    problem = replace(problem, joint_limits=limits, initial=replace(problem.initial, joints=theta[0], guess=None))
    run = xjac.plan(problem)
    hold = _switches(run)[0]
    assert hold.transition == "hold" and run.status == "stopped"
    assert any(h.hit_kind == "algorithmic" and abs(h.time - 1.3178) < 1e-3 for h in run.singularities)
    chain = problem.chain

    def rate(t: float, th: np.ndarray) -> np.ndarray:
        extended = np.vstack([Kinematics(chain, th[None, :]).J[0], np.eye(7)[3]])
        return np.linalg.solve(extended, np.append(problem.path.reference(np.array([t]))[1][0], 0.0))

    k = int(np.searchsorted(run.t, hold.time))
    dense = solve_ivp(
        rate, (hold.time, float(run.t[k])), np.array(hold.joints), method="DOP853", rtol=1e-11, atol=1e-12
    )
    assert np.max(np.abs(run.theta[k] - run.theta[k - 1])) > 1.0  # the swing
    np.testing.assert_allclose(dense.y[:, -1], run.theta[k], atol=1e-6)


def test_the_panda_hold_does_not_depend_on_the_rate() -> None:
    """Held and released at the same times at 0.25 samples/s (samples at 0 and 4 s only: the hold
    begins and ends between them, seen at the continuation's nodes) as at the shipped 50; it once
    went unseen at 0.25 (the limit left between samples) and at 0.5-1 the hold leg reached the
    path's second segment from its own start, off the branch (lost)."""
    problem = load_task(TASKS / "panda_hold.yaml").problem
    times = {}
    for rate in (0.25, 1.0, 50.0):
        run = xjac.plan(replace(problem, settings=replace(problem.settings, rate=rate)))
        assert run.acceptable, [e.message for e in run.events]
        times[rate] = [s.time for s in _switches(run)]
    for rate in (0.25, 1.0):
        np.testing.assert_allclose(times[rate], times[50.0], atol=1e-6)


@pytest.mark.parametrize("joint", [1, 6])
def test_a_panda_position_task_holds_one_joint_and_the_other_three_freedoms_keep_optimizing(joint: int) -> None:
    # panda_line (a position on seven joints: four spare freedoms, joint centering) with one joint's
    # limit drawn half way into the range its free optimum sweeps: held there, and on every held
    # sample the centering's gradient over the other joints lies in the row space of Pinocchio's J
    # without the held column (the three freedoms left keep optimizing)
    problem = load_task(TASKS / "panda_line.yaml").problem
    problem = replace(problem, settings=replace(problem.settings, on_joint_limit="hold"))
    free = xjac.plan(replace(problem, settings=replace(problem.settings, on_joint_limit="continue"))).theta
    assert problem.joint_limits is not None
    limits = problem.joint_limits.copy()
    low, high, start = free[:, joint - 1].min(), free[:, joint - 1].max(), free[0, joint - 1]
    if high - start > start - low:
        limits[joint - 1, 1] = high - 0.5 * (high - start)
    else:
        limits[joint - 1, 0] = low + 0.5 * (start - low)
    problem = replace(problem, joint_limits=limits)
    run = xjac.plan(problem)
    assert run.acceptable and _check_holds(problem, run) == 1
    assert np.all((run.theta >= limits[:, 0]) & (run.theta <= limits[:, 1]))
    model = pin.buildModelFromUrdf(str(TASKS / "robots" / "panda.urdf"))
    data = model.createData()
    frame = model.getFrameId("panda_hand_tcp")
    criterion = problem.constraints["centred"].criterion  # type: ignore[attr-defined]
    keep = [k for k in range(7) if k != joint - 1]
    q = np.zeros(model.nq)
    held = [code for code, name in enumerate(run.constraint_names) if name in problem.holds]
    checked = 0
    for theta in run.theta[np.isin(run.constraint, held)][::4]:
        q[:7] = theta
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3, :7]
        gradient = central_difference(lambda t: criterion.value(Kinematics(problem.chain, t)), theta, 1e-6)
        assert np.max(np.abs(null_space(J[:, keep]).T @ gradient[keep])) < 1e-7
        checked += 1
    assert checked >= 3


def test_a_joint_that_starts_inside_its_margin_is_held_where_it_starts(tmp_path: Path) -> None:
    # joint 3 starts 0.01 rad inside its upper limit (within hold_margin 0.02) and the optimum moves
    # it out: it was left to leave its limit (exit 3); it is held where it starts now (exit 0), the
    # hold's value in its name, which `analyze` reads back from the log
    text = (
        (TASKS / "pick_and_place_hold.yaml")
        .read_text()
        .replace('["-60 deg", "100 deg"]]', '["-60 deg", "1.5308 rad"]]')
    )
    task = tmp_path / "band.yaml"
    task.write_text(text)
    log = tmp_path / "band.mcap"
    done = run_xjac("plan", str(task), "-o", str(log), "--json")
    assert done.returncode == 0, done.stderr
    [switch] = json.loads(done.stdout)["switches"]
    assert switch["transition"] == "hold" and switch["time"] == 0.0 and "@" in switch["to"]
    assert float(switch["to"].rpartition("@")[2]) == switch["joints"][2] < 1.5308
    analyzed = run_xjac("analyze", str(log), "--json")
    assert analyzed.returncode == 0 and json.loads(analyzed.stdout)["verdict"] == "ok", analyzed.stderr
    problem = load_task(task).problem
    run = xjac.plan(problem)
    assert problem.joint_limits is not None and np.all(run.theta[:, 2] <= problem.joint_limits[2, 1])
    _check_holds(problem, run)


def test_holds_at_a_value_of_their_own_are_made_when_asked_for_and_survive_pickling() -> None:
    import pickle

    problem = load_task(TASKS / "pick_and_place_hold.yaml").problem
    name = "manip:hold:joint3:upper@1.735"  # between the hold value 1.7253 and the limit 1.7453
    assert name in problem.constraints
    assert problem.constraints[name].value(Kinematics(problem.chain, np.zeros((1, 3))))[0, 0] == -1.735
    junk = (
        "manip:hold:joint3:upper@nan",
        "manip:hold:joint3:upper@x",
        "manip@1.0",
        "nothing:hold:joint3:upper@1",
        # a log may name any value: one outside [hold value, limit] is not a hold (1e300 overflowed
        # analyze's residuals to infinity, an internal error)
        "manip:hold:joint3:upper@1e300",
        "manip:hold:joint3:upper@1.5",
        "manip:hold:joint3:lower@-0.5",
    )
    for text in junk:
        assert text not in problem.constraints
        with pytest.raises(KeyError):
            problem.constraints[text]
    again = pickle.loads(pickle.dumps(problem.constraints))
    assert "manip:hold:joint3:lower@-1.04" in again and sorted(again.holds) == sorted(problem.holds)


@pytest.mark.parametrize(("arm", "held"), [(2, True), (0, False), (5, False)], ids=["xarm7", "ur5", "talos_left_arm"])
def test_example_robot_data_arms_hold_a_joint_or_say_why_they_cannot(tmp_path: Path, arm: int, held: bool) -> None:
    # The makers' own URDFs (example-robot-data), a joint's limit drawn half way into its free range.
    # The xArm7 on a pose holds it and completes. On a six-axis arm's tool axis (the UR5, the TALOS
    # arm) the spare freedom is the spin, which moves no joint but the last: the hold would leave J_e
    # singular at once (it did: an algorithmic hit at the switch), so it is refused with the reason
    # and the limit is left, said (exit 3).
    from tests.task.test_ecosystem_arms import ARMS, _robots, _task

    relative, base, tip, frame, given = ARMS[arm]
    data = _task(_robots() / relative, base, tip, frame, given)
    data["settings"]["on_joint_limit"] = "hold"
    task = tmp_path / "arm.yaml"
    task.write_text(yaml.safe_dump(data))
    problem = load_task(task).problem
    free = xjac.plan(replace(problem, settings=replace(problem.settings, on_joint_limit="continue"))).theta
    joint = int(np.argmax(free.max(axis=0) - free.min(axis=0)))
    assert problem.joint_limits is not None
    limits = problem.joint_limits.copy()
    low, high, start = free[:, joint].min(), free[:, joint].max(), free[0, joint]
    if high - start > start - low:
        limits[joint, 1] = high - 0.5 * (high - start)
    else:
        limits[joint, 0] = low + 0.5 * (start - low)
    problem = replace(problem, joint_limits=limits, initial=replace(problem.initial, joints=free[0], guess=None))
    run = xjac.plan(problem)
    switches = _switches(run)
    if held:
        assert run.acceptable and [s.transition for s in switches][:1] == ["hold"]
        _check_holds(problem, run)
    else:
        [refused] = switches
        assert refused.transition == "refused" and "so it cannot be held" in refused.message
        assert not run.acceptable and any(v.kind == "joint_limit" for v in run.violations)
        assert not run.singularities  # no hit made up by a singular hold
