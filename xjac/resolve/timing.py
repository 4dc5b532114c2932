"""Timing under limits: the planned joint path re-timed to the fastest timing within joint speed,
joint acceleration and tip speed limits (time-optimal path parametrization, TOPP-RA via toppra).

Retiming changes only *when* each planned configuration is reached: the samples keep their joints,
so the tip stays on its geometric path and every constraint residual is unchanged. The path
parameter is the planned time s; its derivative d theta / ds at the samples is the planned joint
velocity (exact on the branch), and a cubic Hermite spline through the samples with those
derivatives is the geometric path toppra times. Each moving segment of the tip path is re-timed on
its own, from rest to rest; holds stay dwells of their planned duration. With the path velocity
sd (s) and acceleration sdd that toppra returns at the samples,

    dt = 2 ds / (sd_k + sd_{k+1})        (constant sdd between samples)
    theta' = theta_s sd,   theta'' = theta_ss sd^2 + theta_s sdd

and the limits hold at every sample (toppra enforces them there), and between samples: the chord
speed and the mean acceleration between two samples are held to them too (`measures`; a joint
that overran them is timed again under a lowered limit, `ROUNDS`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.events import Event, Passage, Said, Switch, Violation, said
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.model import joint_label, joint_name
from xjac.problem import Problem, Timing
from xjac.run import Binding, Run, TimingReport

#: caps on the path speed sd (times the planned speed) and acceleration sdd [1/s], tried in turn: some
#: bound is needed (at rest every d theta / ds is 0 and sd would be unbounded there), toppra's LP
#: solver fails on some stretches with large ones (measured: 1e3 fails where 1e2 works), and a cap
#: that binds is reported (`path_cap` in the timing report), never silent
#: Attempts: (discretization, sd cap, sdd cap), each solved, the fastest solution kept (a cap only slows a
#: timing down; the real limits hold in all). toppra's LP solver is sensitive to these: each listed one
#: was the only one to solve some stretch in the property tests (tests/resolve/test_timing.py).
CAPS = (
    ("interpolation", 1e3, 1e3),
    ("collocation", 1e3, 1e3),
    ("interpolation", 1e2, 1e2),
    ("collocation", 1e2, 1.0),
    ("interpolation", 1e1, 1e1),
    ("collocation", 1e1, 1.0),
    ("collocation", 1.0, 1.0),
    ("interpolation", 0.1, 0.1),
)
MIN_STEP = 1e-6  # [s] the least time between two retimed samples
#: [s] the longest timing kept (11.6 days): a longer one is refused as infeasible (the plan keeps its
#: own timing, with the limits it breaks listed); limits that slow a path that far are in wrong units,
#: and a log's nanosecond clock ends at 2**63 ns (a velocity limit of 1e-12 reached it)
MAX_DURATION = 1e6
SLACK = 1e-6  # relative: a sample within (1 + SLACK) of its limit respects it (toppra's solver tolerance)


def limits_of(timing: Timing, n: int) -> tuple[FloatArray, FloatArray]:
    """Per-joint velocity and acceleration limits (inf where the task sets none), (n,) each."""
    velocity = (
        np.full(n, np.inf) if timing.max_joint_velocity is None else np.broadcast_to(timing.max_joint_velocity, n)
    )
    acceleration = (
        np.full(n, np.inf)
        if timing.max_joint_acceleration is None
        else np.broadcast_to(timing.max_joint_acceleration, n)
    )
    return np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float)


def tip_speed(problem: Problem, theta: FloatArray, theta_dot: FloatArray) -> FloatArray:
    """|J theta'| at every sample."""
    J = Kinematics(problem.chain, theta).Jp  # the tip position: max_tip_speed is a linear speed
    return np.linalg.norm(np.einsum("kan,kn->ka", J, theta_dot), axis=-1)


def accelerations(t: FloatArray, theta_dot: FloatArray) -> FloatArray:
    """theta'' of the planned timing, by second-order differences of theta' over the samples."""
    if len(t) < 2:
        return np.zeros_like(theta_dot)
    return np.gradient(theta_dot, t, axis=0)


def timed(problem: Problem, run: Run) -> Run:
    """The run retimed under problem.timing (mode retime), or checked against it (mode check)."""
    timing = problem.timing
    if timing is None or run.samples < 2:
        return run
    if timing.mode == "check":
        return replace(run, theta_ddot=accelerations(run.t, run.theta_dot), timing=_report(problem, run, run, "check"))
    try:
        retimed, capped = _retime(problem, run)
    except _Infeasible as why:
        checked = replace(run, theta_ddot=accelerations(run.t, run.theta_dot))
        return replace(checked, timing=replace(_report(problem, run, checked, "retime"), failed=str(why)))
    report = _report(problem, run, retimed, "retime")
    return replace(retimed, timing=replace(report, capped=capped) if capped else report)


class _Infeasible(Exception):
    """toppra found no timing within the limits (or failed numerically) on a stretch."""


def _stretches(problem: Problem, t: FloatArray) -> list[tuple[int, int, bool]]:
    """(first, last, moves) sample ranges of the path's segments over the samples t."""
    out: list[tuple[int, int, bool]] = []
    for segment in problem.path.segments:
        inside = np.flatnonzero((t >= segment.t0 - 1e-12) & (t <= segment.t1 + 1e-12))
        if inside.size == 0:
            continue
        first = out[-1][1] if out else int(inside[0])
        last = int(inside[-1])
        if last > first:
            out.append((first, last, segment.moves))
    return out


#: retiming rounds: after each, the limits of a joint whose chord speed or mean acceleration between
#: two samples exceeds its limit are lowered by that ratio and the path is timed again
ROUNDS = 6


def _retime(problem: Problem, run: Run) -> tuple[Run, bool]:
    """toppra enforces the limits at its grid points; between two logged samples the joints move
    by chords and change speed by differences that can exceed them (measured: 1.34 times the
    acceleration limit). Each round lowers the limits a joint overran between samples, until
    every sample and every interval between two respects them (or ROUNDS end: the report says so)."""
    velocity_limit, acceleration_limit = limits_of(problem.timing, problem.chain.n)  # type: ignore[arg-type]
    v_scale, a_scale = np.ones(problem.chain.n), np.ones(problem.chain.n)
    for _ in range(ROUNDS):
        retimed, capped = _retime_within(problem, run, velocity_limit * v_scale, acceleration_limit * a_scale)
        if not retimed.t[-1] - retimed.t[0] <= MAX_DURATION:  # NaN included
            raise _Infeasible(
                f"the timing within the limits lasts {retimed.t[-1] - retimed.t[0]:.3g} s, more than "
                f"{MAX_DURATION:g} s (are the limits in rad/s and rad/s^2?)"
            )
        speed, acceleration = measures(retimed.t, retimed.theta, retimed.theta_dot, retimed.theta_ddot)
        v_over = np.max(speed, axis=0) / velocity_limit
        a_over = np.max(acceleration, axis=0) / acceleration_limit
        if np.all(v_over <= 1.0 + SLACK) and np.all(a_over <= 1.0 + SLACK):
            break
        v_scale = np.where(v_over > 1.0 + SLACK, v_scale / (v_over * (1.0 + 1e-4)), v_scale)
        a_scale = np.where(a_over > 1.0 + SLACK, a_scale / (a_over * (1.0 + 1e-4)), a_scale)
    return retimed, capped


def measures(
    t: FloatArray, theta: FloatArray, theta_dot: FloatArray, theta_ddot: FloatArray | None
) -> tuple[FloatArray, FloatArray]:
    """Joint speed and acceleration as the limits are checked, (k, n) each: at every sample the
    larger of its own value and those of the intervals on either side (the chord speed
    |theta_{k+1} - theta_k| / dt, the mean acceleration |theta'_{k+1} - theta'_k| / dt), so that
    a limit that holds holds between the samples a log carries too."""
    speed = np.abs(theta_dot).copy()
    acceleration = np.abs(theta_ddot if theta_ddot is not None else accelerations(t, theta_dot)).copy()
    if len(t) >= 2:
        dt = np.maximum(np.diff(t), 1e-300)[:, None]
        for values, between in (
            (speed, np.abs(np.diff(theta, axis=0)) / dt),
            (acceleration, np.abs(np.diff(theta_dot, axis=0)) / dt),
        ):
            values[:-1] = np.maximum(values[:-1], between)
            values[1:] = np.maximum(values[1:], between)
    return speed, acceleration


def _retime_within(
    problem: Problem, run: Run, velocity_limit: FloatArray, acceleration_limit: FloatArray
) -> tuple[Run, bool]:
    new_t = np.zeros(run.samples)
    velocity = np.zeros_like(run.theta_dot)
    acceleration = np.zeros_like(run.theta_dot)
    capped = False
    for first, last, moves in _stretches(problem, run.t):
        part = slice(first, last + 1)
        if not moves or not np.any(run.theta_dot[part]):
            new_t[part] = new_t[first] + (run.t[part] - run.t[first])  # a dwell keeps its duration
            continue
        dt, vel, acc, cap = _stretch(
            problem, run.t[part], run.theta[part], run.theta_dot[part], velocity_limit, acceleration_limit
        )
        capped = capped or cap
        # at least MIN_STEP between samples: at rest two samples can be a chord of 1e-12 rad apart, and
        # log times are nanoseconds (two samples at one time would be one sample to a reader)
        new_t[part] = new_t[first] + np.concatenate([[0.0], np.cumsum(np.maximum(dt, MIN_STEP))])
        velocity[part], acceleration[part] = vel, acc
    if run.samples and new_t[-1] == 0.0 and run.t[-1] > 0:
        raise _Infeasible("nothing moves")
    covered = max((last for _, last, _ in _stretches(problem, run.t)), default=0)
    if covered < run.samples - 1:  # samples past the last segment's end (cannot happen; kept timed as planned)
        new_t[covered + 1 :] = new_t[covered] + (run.t[covered + 1 :] - run.t[covered])
    mapping = (run.t.copy(), new_t)
    events = tuple(_moved(event, mapping) for event in run.events)
    approaches = tuple(replace(a, time=float(np.interp(a.time, *mapping))) for a in run.approaches)
    retimed = replace(run, t=new_t, theta_dot=velocity, theta_ddot=acceleration, events=events, approaches=approaches)
    return retimed, capped


def _stretch(
    problem: Problem,
    s: FloatArray,
    theta: FloatArray,
    theta_s: FloatArray,
    velocity_limit: FloatArray,
    acceleration_limit: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, bool]:
    """toppra on one moving stretch from rest to rest: (dt between samples, theta', theta'', a cap bound).

    Two parametrizations are tried and the faster kept: joint-space arc length (the textbook one:
    the path's tangent has unit norm everywhere, so rest to rest costs nothing extra) and the
    planned time (with the caps below), which solves where near-coincident samples make the arc
    length badly conditioned.
    """
    by_length = _by_arclength(problem, s, theta, theta_s, velocity_limit, acceleration_limit)
    # the joints, and the path parameter itself (ds/ds = 1, |sd| <= SD_MAX): at rest (both ends)
    # every joint's d theta / ds is 0, which leaves sd unbounded there and toppra's sets undefined
    q = np.column_stack([theta, s])
    q_s = np.column_stack([theta_s, np.ones(len(s))])
    path = _HermitePath(s, q, q_s)
    solved = [
        attempt
        for scheme, sd_cap, sdd_cap in CAPS
        if (
            attempt := _solve(
                problem, path, s, velocity_limit, acceleration_limit, scheme, sd_cap, sdd_cap, theta, theta_s
            )
        )
        is not None
    ]
    if not solved and by_length is None:
        raise _Infeasible(f"toppra found no timing within the limits between t = {s[0]:.6f} s and {s[-1]:.6f} s")
    timed_results = []
    for sdd, sd, capped in solved:
        sd = np.maximum(sd, 0.0)
        u = np.append(sdd, sdd[-1])
        theta_ss = path(s, 2)[:, : theta.shape[1]]
        accel = theta_ss * (sd**2)[:, None] + theta_s * u[:, None]
        timed_results.append((_intervals(np.diff(s), sd, sdd), theta_s * sd[:, None], accel, capped))
    if by_length is not None:
        timed_results.append((*by_length, False))
    # every result respects the real limits; a cap only slows a timing down: the fastest is the answer
    return min(timed_results, key=lambda result: float(np.sum(result[0])))


SPACINGS = (1e-6, 1e-3, 1e-2)  # grid spacing over the arc length, tried in turn (toppra fails on some fine grids)


def _by_arclength(
    problem: Problem,
    s: FloatArray,
    theta: FloatArray,
    theta_dot: FloatArray,
    velocity_limit: FloatArray,
    acceleration_limit: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """The first grid spacing of SPACINGS that toppra solves; samples between grid points that end up
    over a limit (a coarse grid) get the whole stretch slowed uniformly until none is."""
    for spacing in SPACINGS:
        found = _on_arclength_grid(problem, theta, theta_dot, velocity_limit, acceleration_limit, spacing)
        if found is not None:
            dt, velocity, acceleration = found
            over = max(
                float(np.max(np.abs(velocity) / velocity_limit)),
                float(np.sqrt(np.max(np.abs(acceleration) / acceleration_limit))),
                1.0,
            )
            timing = problem.timing
            if timing is not None and timing.max_tip_speed is not None:
                over = max(over, float(np.max(tip_speed(problem, theta, velocity))) / timing.max_tip_speed)
            return dt * over, velocity / over, acceleration / over**2
    return None


def _on_arclength_grid(
    problem: Problem,
    theta: FloatArray,
    theta_dot: FloatArray,
    velocity_limit: FloatArray,
    acceleration_limit: FloatArray,
    spacing: float,
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """toppra on the stretch parametrized by joint-space arc length sigma (chords between samples),
    unit tangents theta_dot / |theta_dot| (the chord direction where the arm is at rest). Samples
    closer than `spacing` of the stretch's length to the previous grid point are not grid points: their
    time and velocity come from the constant path acceleration of their interval. None on failure."""
    chords = np.linalg.norm(np.diff(theta, axis=0), axis=1)
    sigma = np.concatenate([[0.0], np.cumsum(chords)])
    total = float(sigma[-1])
    if not total > 0:
        return None
    grid = [0]
    for k in range(1, len(sigma)):
        if sigma[k] - sigma[grid[-1]] >= spacing * total:
            grid.append(k)
    if grid[-1] != len(sigma) - 1:
        grid[-1] = len(sigma) - 1
    if len(grid) < 2:
        return None
    index = np.array(grid)
    speed = np.linalg.norm(theta_dot, axis=1)
    tangent = theta_dot / np.maximum(speed, 1e-300)[:, None]
    for k in map(int, np.flatnonzero(speed < 1e-12 * max(float(np.max(speed)), 1e-300))):
        a, b = (k, k + 1) if k + 1 < len(theta) else (k - 1, k)
        tangent[k] = (theta[b] - theta[a]) / max(float(np.linalg.norm(theta[b] - theta[a])), 1e-300)
    path = _HermitePath(sigma[index], theta[index], tangent[index])
    found = None
    for scheme in ("interpolation", "collocation"):
        found = _solve(
            problem,
            path,
            sigma[index],
            velocity_limit,
            acceleration_limit,
            scheme,
            None,
            None,
            theta[index],
            tangent[index],
        )
        if found is not None:
            break
    if found is None:
        return None
    sdd_grid, sd_grid, _ = found
    sd_grid = np.maximum(sd_grid, 0.0)
    interval = np.clip(np.searchsorted(sigma[index], sigma, side="right") - 1, 0, len(index) - 2)
    base = sigma[index][interval]
    sdd = sdd_grid[interval]
    sd = np.sqrt(np.maximum(sd_grid[interval] ** 2 + 2.0 * sdd * (sigma - base), 0.0))
    dt = _intervals(chords, sd, sdd[:-1])
    velocity = path(sigma, 1) * sd[:, None]
    acceleration = path(sigma, 2) * (sd**2)[:, None] + path(sigma, 1) * sdd[:, None]
    return dt, velocity, acceleration


def _intervals(ds: FloatArray, sd: FloatArray, sdd: FloatArray) -> FloatArray:
    """Time between samples at constant path acceleration: 2 ds / (sd_k + sd_k+1), or from rest
    sqrt(2 ds / |sdd|)."""
    sd = np.maximum(sd, 0.0)
    total = sd[:-1] + sd[1:]
    return np.where(
        total > 1e-12, 2.0 * ds / np.maximum(total, 1e-300), np.sqrt(2.0 * ds / np.maximum(np.abs(sdd), 1e-300))
    )


def _solve(
    problem: Problem,
    path: _HermitePath,
    s: FloatArray,
    velocity_limit: FloatArray,
    acceleration_limit: FloatArray,
    scheme: str,
    sd_cap: float | None,
    sdd_cap: float | None,
    theta: FloatArray,
    theta_s: FloatArray,
) -> tuple[FloatArray, FloatArray, bool] | None:
    """toppra's (sdd, sd) at the samples under the limits and the caps, whether a cap binds; None on failure."""
    try:
        import toppra.algorithm
        import toppra.constraint
    except ImportError:
        raise ModelError("timing: retiming needs toppra: pip install 'xjac[timing]' (or mode: check)") from None

    timing = problem.timing
    assert timing is not None
    vmax = velocity_limit if sd_cap is None else np.append(velocity_limit, sd_cap)
    if timing.max_tip_speed is not None:
        # |dx/ds| sd <= v_tip is a bound on sd alone: folded into every joint's speed bound at s,
        # v_i(s) = min(v_i, v_tip |theta_i'(s)| / |dx/ds|), so that |theta_i'| sd <= v_i(s) for all i
        # holds exactly when both the joint limits and the tip limit do
        from scipy.interpolate import CubicHermiteSpline  # imported where used: retiming only

        speed_s = CubicHermiteSpline(
            s, tip_speed(problem, theta, theta_s), np.gradient(tip_speed(problem, theta, theta_s), s)
        )
        tip_limit = timing.max_tip_speed

        def bounds(at: FloatArray) -> FloatArray:
            slope = np.abs(path(np.atleast_1d(at), 1)[0])
            dx = float(abs(speed_s(float(np.atleast_1d(at)[0]))))
            varying = vmax.copy()
            if dx > 1e-300:
                varying = np.minimum(varying, np.maximum(tip_limit * slope / dx, 1e-12))
            return np.column_stack([-varying, varying])

        velocity = toppra.constraint.JointVelocityConstraintVarying(bounds)
    else:
        velocity = toppra.constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax]))
    amax = acceleration_limit if sdd_cap is None else np.append(acceleration_limit, sdd_cap)
    kind = toppra.constraint.DiscretizationType
    discretization = kind.Interpolation if scheme == "interpolation" else kind.Collocation
    acceleration = toppra.constraint.JointAccelerationConstraint(np.column_stack([-amax, amax]), discretization)
    constraints = [velocity, acceleration]
    solver = toppra.algorithm.TOPPRA(constraints, path, gridpoints=s, parametrizer="ParametrizeConstAccel")
    result = solver.compute_parameterization(0.0, 0.0)
    sdd, sd = result[0], result[1]
    if sd is None or not np.all(np.isfinite(sd)) or not np.all(np.isfinite(sdd)):
        return None
    capped = sd_cap is not None and sdd_cap is not None
    capped = capped and bool(np.max(sd) >= 0.999 * sd_cap or np.max(np.abs(sdd)) >= 0.999 * sdd_cap)  # type: ignore[operator]
    return sdd, sd, capped


class _HermitePath:
    """The geometric path toppra times: a cubic Hermite spline through the samples with their exact
    derivatives (scipy), in the interface toppra's algorithms call."""

    def __init__(self, s: FloatArray, q: FloatArray, q_s: FloatArray) -> None:
        from scipy.interpolate import CubicHermiteSpline  # imported where used: retiming only

        self.spline = CubicHermiteSpline(s, q, q_s, axis=0)
        self.interval = np.array([s[0], s[-1]])

    def __call__(self, positions: FloatArray, order: int = 0) -> FloatArray:
        return np.asarray(self.spline(positions, order), dtype=float)

    @property
    def dof(self) -> int:
        return int(self.spline.c.shape[-1])

    @property
    def path_interval(self) -> FloatArray:
        return self.interval

    @property
    def waypoints(self) -> None:
        return None


def _moved(event: Event, mapping: tuple[FloatArray, FloatArray]) -> Event:
    """An event at its retimed time (passages and transitions with their retimed spans): its message
    is written from its fields (events.Said), so it says the retimed times, with the planned one noted."""
    old, new = mapping

    def at(time: float) -> float:
        return float(np.interp(time, old, new))

    note = f" (planned t = {event.time:.6f} s; retimed)"
    message = event.said + note if isinstance(event.said, Said) else said(event.said, note)
    if isinstance(event, Passage):
        return replace(event, time=at(event.time), start=at(event.start), end=at(event.end), said=message)
    if isinstance(event, Switch) and event.duration is not None:
        duration = at(event.time + event.duration) - at(event.time)
        return replace(event, time=at(event.time), duration=duration, said=message)
    return replace(event, time=at(event.time), said=message)


def _report(problem: Problem, planned: Run, run: Run, mode: str) -> TimingReport:
    timing = problem.timing
    assert timing is not None
    velocity_limit, acceleration_limit = limits_of(timing, problem.chain.n)
    speed, acceleration = measures(run.t, run.theta, run.theta_dot, run.theta_ddot)
    v_ratio = speed / velocity_limit
    a_ratio = acceleration / acceleration_limit
    tip_ratio = None
    if timing.max_tip_speed is not None:
        tip_ratio = tip_speed(problem, run.theta, run.theta_dot) / timing.max_tip_speed
    binding = _binding(run, v_ratio, "joint_velocity") + _binding(run, a_ratio, "joint_acceleration")
    if tip_ratio is not None:
        binding += _binding(run, tip_ratio[:, None], "tip_speed")
    return TimingReport(
        mode,
        float(planned.t[-1] - planned.t[0]),
        float(run.t[-1] - run.t[0]),
        tuple(float(v) for v in np.max(v_ratio, axis=0)),
        tuple(float(v) for v in np.max(a_ratio, axis=0)),
        None if tip_ratio is None else float(np.max(tip_ratio)),
        tuple(sorted(binding, key=lambda b: b.time)[:8]),
    )


def _binding(run: Run, ratio: FloatArray, limit: str) -> list[Binding]:
    """The start of every stretch where a column of `ratio` is at >= 99.9 % of its limit."""
    out = []
    for column in range(ratio.shape[1]):
        tight = ratio[:, column] >= 0.999
        starts = np.flatnonzero(tight & ~np.concatenate([[False], tight[:-1]]))
        joint = 0 if limit == "tip_speed" else column + 1
        out += [Binding(float(run.t[k]), limit, joint, float(run.sigma_min_Je[k])) for k in starts[:3]]
    return out


def timing_violations(
    problem: Problem, t: FloatArray, theta: FloatArray, theta_dot: FloatArray, theta_ddot: FloatArray | None
) -> list[Violation]:
    """Samples over a joint speed, joint acceleration or tip speed limit (beyond SLACK), the joints'
    measured at the samples and between them (`measures`)."""
    timing = problem.timing
    if timing is None or len(t) < 2:
        return []
    velocity_limit, acceleration_limit = limits_of(timing, problem.chain.n)
    speed, acceleration = measures(t, theta, theta_dot, theta_ddot)  # at the samples and between them
    out = []
    checks = [
        ("joint_speed", speed, velocity_limit),
        ("joint_acceleration", acceleration, acceleration_limit),
    ]
    if timing.max_tip_speed is not None:
        speed = tip_speed(problem, theta, theta_dot)[:, None]
        checks.append(("tip_speed", speed, np.array([timing.max_tip_speed])))
    for kind, values, limits in checks:
        for column, limit in enumerate(limits):
            bad = values[:, column] > limit * (1.0 + SLACK)
            if np.any(bad):
                worst = int(np.argmax(np.where(bad, values[:, column], -np.inf)))
                where = "tip" if kind == "tip_speed" else joint_label(problem.chain, column + 1)
                first = int(np.argmax(bad))
                out.append(
                    Violation(
                        kind,
                        float(t[first]),
                        float(t[worst]),
                        float(values[worst, column]),
                        int(bad.sum()),
                        where,
                        float(limit),
                        joint="" if kind == "tip_speed" else joint_name(problem.chain, column + 1),
                    )
                )
    return out
