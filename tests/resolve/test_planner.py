"""The planner beyond the paper's examples: methods, start configurations, policies, no NaN."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from tests.conftest import TASKS
from xjac.errors import PlanningError
from xjac.kinematics.cache import Kinematics
from xjac.problem import Initial
from xjac.resolve.planner import plan
from xjac.run import PER_SAMPLE, Run
from xjac.task.entry import load_task


def problem(name: str, **changes):  # noqa: ANN003, ANN201
    p = load_task(TASKS / name).problem
    return replace(p, **changes) if changes else p


@pytest.mark.parametrize("method", ["pseudoinverse", "gradient_projection"])
def test_the_exact_textbook_laws_track_the_tip_to_the_planners_accuracy(method: str) -> None:
    base = problem("ex3_1_manipulability.yaml")
    exact = plan(base)
    run = plan(replace(base, method=method, initial=Initial(joints=exact.theta[0])))
    assert run.status == "completed" and run.method == method
    assert np.max(run.tracking_error) < 1e-9  # DOP853 on the law alone: no feedback, no projection
    assert np.all(np.isfinite(run.theta_dot))
    if method == "pseudoinverse":  # eq. 3.2 knows nothing of the optimum: it drifts off G = 0
        assert np.max(run.residual) > 1e-3


def test_textbook_damped_least_squares_lags_the_path_as_its_damping_says() -> None:
    """theta' = J^T (J J^T + lambda^2 I)^-1 x' is biased by design: the tip lags the path, and the
    verdict says so (exit 3); with tip_projection on it is held on the path again."""
    from dataclasses import replace as with_

    base = problem("ex3_1_manipulability.yaml")
    exact = plan(base)
    start = Initial(joints=exact.theta[0])
    textbook = plan(replace(base, method="damped_least_squares", initial=start))
    error = float(np.max(textbook.tracking_error))
    assert 1e-6 < error < 0.1 and not textbook.acceptable
    assert [v.kind for v in textbook.violations] == ["tracking"]
    # the velocity law itself, sample by sample: J^T (J J^T + lambda^2 I)^-1 x'
    kin = Kinematics(base.chain, textbook.theta[5])
    J, lam = kin.J, base.settings.damping
    _, x_dot = base.path.reference(textbook.t[5:6])
    expected = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(2), x_dot[0])
    np.testing.assert_allclose(textbook.theta_dot[5], expected, atol=1e-9)
    projected = plan(
        replace(base, method="damped_least_squares", initial=start, settings=with_(base.settings, tip_projection=True))
    )
    assert np.max(projected.tracking_error) < 1e-9 and projected.acceptable


def test_gradient_projection_climbs_towards_the_optimum() -> None:
    base = problem("ex3_1_manipulability.yaml")
    start = np.array([-0.5, 0.4, 1.2])  # tip somewhere, not on the optimum
    x0 = Kinematics(base.chain, start).tip
    from xjac.paths import Hold, PathSegment, TipPath

    held = replace(
        base,
        path=TipPath((PathSegment(Hold(x0), 0.0, 5.0),)),
        method="gradient_projection",
        initial=Initial(joints=start),
        settings=replace(base.settings, gain=2.0),
    )
    run = plan(held)
    assert run.criterion[-1] > run.criterion[0]
    assert run.residual[-1] < 0.02 * run.residual[0]
    assert np.max(run.tracking_error) < 1e-9


def test_given_joints_off_the_constraint_are_projected_and_reported() -> None:
    base = problem("ex3_1_manipulability.yaml")
    run = plan(replace(base, initial=Initial(joints=np.array([-0.7, 1.0, 1.05]))))
    [projected] = [e for e in run.events if e.kind == "start_projected"]
    assert projected.data["correction"] > 1e-3
    assert abs(run.theta[0, 1] - run.theta[0, 2]) < 1e-9


def test_a_start_that_cannot_be_reached_is_a_clear_error() -> None:
    # links (1, 1, 0.3) with theta2 = theta3 put the tip at |1 + e^{ia} + 0.3 e^{2ia}| >= 0.3 from
    # the base; a start at radius 0.1 is inside the arm's reach but on no configuration of the
    # constraint.
    from xjac.kinematics.chain import Chain
    from xjac.paths import Hold, PathSegment, TipPath

    base = problem("ex3_1_closed_chain.yaml")
    unreachable = replace(
        base,
        chain=Chain(np.array([1.0, 1.0, 0.3])),
        path=TipPath((PathSegment(Hold(np.array([0.1, 0.0])), 0.0, 1.0),)),
        initial=Initial(),
    )
    with pytest.raises(PlanningError, match="initial.auto: at t = 0 s, no configuration"):
        plan(unreachable)


def test_continue_past_a_fold_keeps_the_tip_exact_and_reports_the_residual() -> None:
    base = problem("ex3_2_singular.yaml")
    run = plan(replace(base, settings=replace(base.settings, on_singularity="continue")))
    assert run.status == "completed" and run.t[-1] == pytest.approx(3.0)
    [hit] = run.singularities
    assert hit.data["passed"] and hit.data["shape"] == "fold"
    assert np.max(run.tracking_error) < 1e-9
    after = run.t > hit.time + 0.05
    assert np.max(run.residual[after]) > 1e-3  # G cannot hold past a fold: said, not hidden
    steps = np.abs(np.diff(run.theta[run.t > hit.time], axis=0))
    assert np.max(steps) < base.settings.passage_speed / base.settings.rate * 1.5 + 0.05


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(TASKS.glob("*.yaml")), ids=lambda path: path.stem)
def test_no_nan_or_infinity_in_any_run(path) -> None:  # noqa: ANN001
    """Every shipped task as shipped, and with the other on_singularity policy where it meets a
    singularity (without one the policy changes nothing): every per-sample array finite."""
    p = load_task(path).problem
    shipped = p.settings.on_singularity
    run = plan(p)
    runs = [(shipped, run)]
    if run.singularities:
        other = "continue" if shipped == "stop" else "stop"
        runs.append((other, plan(replace(p, settings=replace(p.settings, on_singularity=other)))))
    for policy, each in runs:
        for name in PER_SAMPLE:  # every per-sample array of a Run (theta_ddot only when timed)
            if getattr(each, name) is None:
                continue
            assert np.all(np.isfinite(getattr(each, name))), (path.name, policy, name)


def test_the_sample_check_finds_a_crossing_continuation_did_not_report() -> None:
    # Take a run that crosses the closed chain, forget its hit, and let the sample check find it.
    from xjac.resolve.checks.sample_check import missed_crossings

    base = problem("ex3_1_closed_chain.yaml")
    run = plan(replace(base, settings=replace(base.settings, on_singularity="continue")))
    forgotten = replace(run, events=tuple(e for e in run.events if e.kind != "singularity"))
    [found] = missed_crossings(base, forgotten, np.ones(run.samples, dtype=bool))
    assert found.data["kind"] == "algorithmic" and found.data["shape"] == "crossing"
    assert found.time == pytest.approx(1.0, abs=1e-6)
    assert missed_crossings(base, run, np.ones(run.samples, dtype=bool)) == []  # nothing left once reported


def test_every_velocity_law_meets_the_tip_velocity() -> None:
    # One signature for all methods; each satisfies J theta' = x' (eq. 3.1) away from singularities,
    # and the extended Jacobian's also dG/dtheta theta' = -k G (eq. 3.4 with its restoring term).
    from xjac.kinematics.chain import Chain
    from xjac.problem import Settings
    from xjac.redundancy.constraints import Optimal
    from xjac.redundancy.criteria import Sin2
    from xjac.resolve.methods.methods import VELOCITIES

    chain, constraint = Chain(np.ones(3)), Optimal(Sin2())
    theta, x_dot = np.array([[0.3, 1.1, -0.6], [-1.0, 0.7, 0.9]]), np.array([[0.2, -0.5], [1.0, 0.3]])
    kin = Kinematics(chain, theta)
    for name, velocity in VELOCITIES.items():
        settings = Settings(damping=1e-6)
        theta_dot = velocity(constraint, settings, kin, x_dot)
        np.testing.assert_allclose(np.einsum("kab,kb->ka", kin.J, theta_dot), x_dot, atol=1e-6, err_msg=name)
    theta_dot = VELOCITIES["extended_jacobian"](constraint, Settings(gain=2.0), kin, x_dot)
    row = constraint.jacobian(kin)[:, 0, :]
    np.testing.assert_allclose(np.sum(row * theta_dot, axis=1), -2.0 * constraint.value(kin)[:, 0], atol=1e-12)


def test_samples_stay_on_the_branch_continuation_traced_even_when_the_prediction_is_poor() -> None:
    """With only the first and last continuation node, Newton from the Hermite prediction lands on
    another preimage (2.9 rad away on avoid_class2); on_branch notices the jump and re-reaches the
    sample by marching along the branch, giving the samples of the full trace."""
    from xjac.resolve.branch.continuation import Branch, start_node, trace
    from xjac.resolve.branch.follow import on_branch
    from xjac.resolve.branch.sampling import correct, predict
    from xjac.resolve.branch.start import solve_start

    p = problem("avoid_class2.yaml")
    theta, _ = solve_start(p)
    branch = Branch(p.chain, p.constraint, p.path.segments[0].geometry)
    traced = trace(branch, start_node(branch, theta, 0.0), 1e-3, True)
    u = np.linspace(0.0, traced.nodes[-1].u, 40)
    still = np.zeros((u.size, 2))  # x'(t) at the samples: only the kernel's diagnostics use it
    reference, _, _ = on_branch(branch, traced.nodes, u, still)
    sparse = [traced.nodes[0], traced.nodes[-1]]
    # the plain cubic between the two nodes (no linear fallback): Newton from it jumps
    a, b = sparse
    h = b.u - a.u
    s = ((u - a.u) / h)[:, None]
    slope_a, slope_b = a.tangent[:-1] / a.tangent[-1], b.tangent[:-1] / b.tangent[-1]
    cubic = (
        (2 * s**3 - 3 * s**2 + 1) * a.theta
        + (s**3 - 2 * s**2 + s) * h * slope_a
        + (-2 * s**3 + 3 * s**2) * b.theta
        + (s**3 - s**2) * h * slope_b
    )
    plain, _ = correct(branch, cubic, u)
    assert np.max(np.abs(plain - reference)) > 1.0  # the jump this guards against
    assert predict(sparse, u, branch.numerics).shape == cubic.shape
    fixed, error, _ = on_branch(branch, sparse, u, still)
    np.testing.assert_allclose(fixed, reference, atol=1e-9)
    assert np.max(error) < 1e-12


@pytest.mark.parametrize("policy", ["stop", "continue"])
def test_a_joint_centering_start_is_not_wrapped_off_its_optimum(tmp_path, policy: str) -> None:  # type: ignore[no-untyped-def]
    """Found by the reference property test (sums on four to six links): the start solve wrapped
    each joint to (-pi, pi], but joint centering is not periodic, so the wrapped optimum (joint 4
    at 3.27 rad, wrapped to -3.01) was 0.116 off G = 0 and 4 cm off the path; `stop` ended the plan
    at its first sample, `continue` walked a 0.4 s passage from t = 0 and said ok. The start is now
    wrapped only where a whole turn changes nothing: on G = 0, the tip on its path, planned to the
    end as the reference plans it."""
    from tests.conftest import ROOT, write
    from xjac.redundancy.projection import start_residual
    from xjac.resolve.branch.start import solve_start

    text = (ROOT / "tests" / "found_tasks" / "centered_five_link.yaml").read_text()
    problem = load_task(
        write(tmp_path, "c.yaml", text.replace("on_singularity: stop", f"on_singularity: {policy}"))
    ).problem
    theta, _ = solve_start(problem)
    residual = start_residual(problem.chain, problem.constraint, problem.path.start, theta)
    assert float(np.max(np.abs(residual))) <= problem.settings.tolerance
    assert theta[3] > np.pi  # the optimum itself, a whole turn from (-pi, pi]
    run = plan(problem)
    assert run.status == "completed" and not run.singularities
    assert float(np.max(run.residual)) < 1e-9 and float(np.max(run.tracking_error)) < 1e-9


def test_a_segment_without_samples_of_its_own_is_still_followed() -> None:
    """A 0.3 s segment between two samples 2 s apart: it was skipped, the next segment started from
    a configuration off its branch and the plan was lost there; it is followed to its end now, and
    the plan ends where the finely sampled one does."""
    from xjac.kinematics.chain import Chain
    from xjac.paths import Line, PathSegment, TipPath
    from xjac.problem import Initial, Problem, Settings
    from xjac.redundancy.constraints import Optimal
    from xjac.redundancy.criteria import Sin2

    a, b, c, d = np.array([2.5, 0.3]), np.array([2.0, 1.0]), np.array([1.6, 1.2]), np.array([1.2, 0.5])
    path = TipPath(
        (
            PathSegment(Line(a, b), 0.0, 1.0, "linear"),
            PathSegment(Line(b, c), 1.0, 0.3, "linear"),
            PathSegment(Line(c, d), 1.3, 1.0, "linear"),
        )
    )

    def at(rate: float) -> Run:
        constraints = {"c": Optimal(Sin2(), "maximize")}
        guess = Initial(guess=np.array([-0.7, 0.7, 0.7]))
        return plan(
            Problem("short", Chain(np.ones(3)), path, constraints, "c", initial=guess, settings=Settings(rate=rate))
        )

    coarse, fine = at(0.5), at(100.0)
    assert coarse.t.tolist() == [0.0, 2.0, 2.3] and coarse.acceptable
    np.testing.assert_allclose(coarse.theta[-1], fine.theta[-1], atol=1e-9)
