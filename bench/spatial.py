"""xjac on a 7-joint pose task against what a Pinocchio user writes today, timed in one process.

The task: tasks/panda_pose.yaml (Franka Panda from its URDF; the gripper held pointing down along a
line, then turned 45 deg on a hold; one redundant freedom, resolved by joint centering), planned at
10,001 samples. Timed alternately, REPEATS runs each, medians:

(x) xjac: the extended Jacobian, every diagnostic and the verdict, with the compiled backend and
    with the numpy backend; and, in a separate run, the time the plan spends inside the compiled
    backend's batched calls (Newton, J_e and the diagnostics of every sample: its per-sample cost);
(a) the loop: Pinocchio's frame Jacobian (6 rows, LOCAL_WORLD_ALIGNED) in an explicit Euler loop at
    the same samples, theta' = J^T (J J^T + lambda^2 I)^-1 (x' + K e) + (I - J^+ J)(-grad g): damped
    least squares with tip feedback (e the pose error) plus the null-space gradient of the same
    criterion, from the same start;
(b) solve_ivp DOP853 at rtol = atol = 1e-12 on theta' = J_e^-1 [x'; 0], J from Pinocchio, G = N . grad g
    with N the oriented null vector of J, dG/dtheta by central differences of G (h = 1e-6), dense
    output at the sample times.

Reported for each: the time, the ratio to xjac, the largest pose error (position [m], orientation
[rad], by Pinocchio) and the largest |N . grad g| (the optimality condition). Run:
`python -m bench.spatial` (needs `pin`, in the test extras); NUMBA_NUM_THREADS=1 for one core.
Prints one JSON object.
"""

from __future__ import annotations

import json
import os
import statistics
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from xjac.kinematics.spatial import rotation_matrix, rotation_vector
from xjac.problem import Initial
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 5
SAMPLES = 10_001
DAMPING = 1e-3
GAIN = 20.0  # [1/s] the loop's tip feedback (stable: GAIN * dt << 1)


class Arm:
    """Pinocchio's model of the task's URDF: the tool frame's pose and 6-row Jacobian."""

    def __init__(self, urdf: Path, tip: str) -> None:
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.data = self.model.createData()
        self.frame = self.model.getFrameId(tip)

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.pin.framesForwardKinematics(self.model, self.data, q)
        placement = self.data.oMf[self.frame]
        return placement.translation.copy(), placement.rotation.copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        pin = self.pin
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame, pin.LOCAL_WORLD_ALIGNED)


def centering(center: np.ndarray, width: np.ndarray) -> Any:
    return lambda q: 2.0 * (q - center) / width**2


def null_vector(J: np.ndarray) -> np.ndarray:
    """The unit null vector of a 6 x 7 J, oriented so that det [J; N^T] > 0."""
    N = np.linalg.svd(J)[2][-1]
    return N if np.linalg.det(np.vstack([J, N])) > 0 else -N


def loop(arm: Arm, theta0: np.ndarray, t: np.ndarray, x: np.ndarray, v: np.ndarray, grad: Any) -> np.ndarray:
    """(a) explicit Euler on DLS with tip feedback plus the null-space descent of the criterion."""
    theta = theta0.copy()
    out = np.empty((t.size, theta.size))
    out[0] = theta
    eye6, eye = np.eye(6), np.eye(theta.size)
    for k in range(1, t.size):
        J = arm.jacobian(theta)
        p, R = arm.pose(theta)
        error = np.concatenate([x[k - 1, :3] - p, rotation_vector(rotation_matrix(x[k - 1, 3:]) @ R.T)])
        dls = J.T @ np.linalg.solve(J @ J.T + DAMPING**2 * eye6, v[k - 1] + GAIN * error)
        null = eye - np.linalg.pinv(J) @ J
        theta = theta + (t[k] - t[k - 1]) * (dls - null @ grad(theta))
        out[k] = theta
    return out


def careful(arm: Arm, problem: Any, theta0: np.ndarray, t: np.ndarray, grad: Any) -> np.ndarray:
    """(b) DOP853 at 1e-12 on theta' = J_e^-1 [x'; 0] with Pinocchio's J and dG by differences."""
    from scipy.integrate import solve_ivp

    def G(q: np.ndarray) -> float:
        return float(null_vector(arm.jacobian(q)) @ grad(q))

    def rhs(time_s: float, q: np.ndarray) -> np.ndarray:
        J = arm.jacobian(q)
        h = 1e-6
        dG = np.array([(G(q + h * e) - G(q - h * e)) / (2 * h) for e in np.eye(q.size)])
        velocity = problem.path.reference(np.array([time_s]))[1][0]
        return np.linalg.solve(np.vstack([J, dG]), np.append(velocity, 0.0))

    done = solve_ivp(rhs, (t[0], t[-1]), theta0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    return done.sol(t).T


def errors(arm: Arm, theta: np.ndarray, x: np.ndarray, grad: Any) -> dict[str, float]:
    """Largest position [m] and orientation [rad] error and |N . grad g| over the samples."""
    position, angle, optimality = 0.0, 0.0, 0.0
    for q, target in zip(theta, x, strict=True):
        p, R = arm.pose(q)
        position = max(position, float(np.linalg.norm(p - target[:3])))
        angle = max(angle, float(np.linalg.norm(rotation_vector(R @ rotation_matrix(target[3:]).T))))
        optimality = max(optimality, abs(float(null_vector(arm.jacobian(q)) @ grad(q))))
    return {"max_position_error_m": position, "max_orientation_error_rad": angle, "max_abs_G": optimality}


def backend_time(problem: Any) -> float:
    """The seconds one plan spends inside the compiled backend's batched calls (correct, diagnose,
    check): the per-sample numerics, without the planner's Python around them (continuation nodes,
    the path, the verdict). Timed by wrapping those methods for the one run."""
    from xjac.numerics.compiled import Compiled

    spent = [0.0]
    saved = {name: getattr(Compiled, name) for name in ("correct", "diagnose", "check")}

    def wrapped(original: Any) -> Any:
        def call(self: Any, *args: Any, **kwargs: Any) -> Any:
            begin = time.perf_counter()
            try:
                return original(self, *args, **kwargs)
            finally:
                spent[0] += time.perf_counter() - begin

        return call

    try:
        for name, original in saved.items():
            setattr(Compiled, name, wrapped(original))
        plan(problem)
    finally:
        for name, original in saved.items():
            setattr(Compiled, name, original)
    return spent[0]


def timed(function: Any) -> float:
    begin = time.perf_counter()
    function()
    return time.perf_counter() - begin


def main() -> None:
    loaded = load_task(ROOT / "tasks" / "panda_pose.yaml")
    base = loaded.problem
    rate = (SAMPLES - 1) / base.path.duration
    compiled = replace(base, settings=replace(base.settings, rate=rate, kernel="compiled"))
    numpy = replace(compiled, settings=replace(compiled.settings, kernel="numpy"))
    criterion = base.constraint.criterion  # type: ignore[attr-defined]
    grad = centering(np.broadcast_to(criterion.center, 7), np.broadcast_to(criterion.width, 7))
    arm = Arm(ROOT / "tasks" / "robots" / "panda.urdf", "panda_hand_tcp")
    run = plan(compiled)  # compiles (or loads) the kernel
    t, x, v = run.t, *compiled.path.reference(run.t)
    theta0 = run.theta[0]  # the same start for all: on the path and on G = 0 (xjac's start search,
    # about 0.05 s, is not timed: each method is given this start, xjac as initial.joints)
    compiled = replace(compiled, initial=Initial(joints=theta0))
    numpy = replace(numpy, initial=Initial(joints=theta0))
    times: dict[str, list[float]] = {"xjac": [], "xjac_numpy": [], "loop": [], "solve_ivp": [], "backend": []}
    for _ in range(REPEATS):
        times["xjac"].append(timed(lambda: plan(compiled)))
        times["backend"].append(backend_time(compiled))
        times["xjac_numpy"].append(timed(lambda: plan(numpy)))
        times["loop"].append(timed(lambda: loop(arm, theta0, t, x, v, grad)))
        times["solve_ivp"].append(timed(lambda: careful(arm, compiled, theta0, t, grad)))
    medians = {key: statistics.median(value) for key, value in times.items()}
    careful_s = medians["solve_ivp"]
    careful_theta = careful(arm, compiled, theta0, t, grad)
    loop_theta = loop(arm, theta0, t, x, v, grad)
    print(
        json.dumps(
            {
                "bench": "spatial_panda_pose",
                "samples": int(t.size),
                "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "all"),
                "load_average_1min": os.getloadavg()[0],
                "xjac_s": medians["xjac"],
                "xjac_us_per_sample": 1e6 * medians["xjac"] / t.size,
                "compiled_backend_us_per_sample": 1e6 * medians["backend"] / t.size,
                "xjac_numpy_s": medians["xjac_numpy"],
                "loop_s": medians["loop"],
                "solve_ivp_s": careful_s,
                "loop_over_xjac": medians["loop"] / medians["xjac"],
                "solve_ivp_over_xjac": careful_s / medians["xjac"],
                "loop_over_xjac_numpy": medians["loop"] / medians["xjac_numpy"],
                "xjac": errors(arm, run.theta, x, grad),
                "loop": errors(arm, loop_theta, x, grad),
                "solve_ivp": errors(arm, careful_theta, x, grad),
            }
        )
    )


if __name__ == "__main__":
    main()
