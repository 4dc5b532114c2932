"""xjac against the QP IK users pick today (pink) and the Pinocchio loop, on the spatial circle and
line, in one process, alternating: `python -m bench.peers` (needs the `bench` extra: pin-pink and
daqp; `pin` from the test extras).

Tasks: tasks/panda_circle.yaml (a pose circle, 10 laps, manipulability) and tasks/panda_line.yaml (a
position line, joint centering), each at its shipped rate (dt = 1 / rate), from xjac's own start.

(x) xjac: `plan` with the task's default settings (the backend `auto` takes), the whole plan: start
    solve, trace, every sample's Newton and diagnostics, the verdict;
(p) pink 4 (Pinocchio + daqp): a FrameTask on the tool frame (position cost 1, orientation cost 1 for
    the pose task, 0 for the position task) and a PostureTask (cost 1e-3) at the start, per step the
    frame target set to x(t_k), v = solve_ik(..., dt, solver="daqp"), integrate_inplace(v, dt);
(a) on the pose task, the Pinocchio loop of bench.spatial (explicit Euler on damped least squares
    with tip feedback, plus the null-space descent of joint centering about the start; it is written
    for six task rows, so the position line has no loop row).

CPU time (time.process_time) of each, medians of REPEATS, per sample; the largest position and
orientation error by Pinocchio at the sample times; for xjac the largest |G| (its criterion's
optimality), for pink and the loop the largest posture residual |q - q_start|; and the drift per
lap on the circle, the largest |q(end of lap k) - q(start)| (a repeatable joint path returns to its
start after every lap). Prints one JSON object per task and peer, and a last line with the machine.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.spatial import Arm, loop
from bench.tasks import machine
from xjac.kinematics.spatial import rotation_matrix, rotation_vector
from xjac.problem import Problem
from xjac.resolve.planner import plan
from xjac.task.entry import load_task

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 3
TASKS = ("panda_circle", "panda_line")
POSTURE_COST = 1e-3


def cpu(function: Any) -> float:
    begin = time.process_time()
    function()
    return time.process_time() - begin


def pink_run(arm: Arm, theta0: np.ndarray, t: np.ndarray, x: np.ndarray, pose: bool) -> np.ndarray:
    """(p) pink's QP IK stepping the tool frame along x(t) from theta0."""
    import pink
    import pinocchio as pin
    from pink.tasks import FrameTask, PostureTask

    configuration = pink.Configuration(arm.model, arm.data, theta0.copy())
    frame = FrameTask(arm.model.frames[arm.frame].name, position_cost=1.0, orientation_cost=1.0 if pose else 0.0)
    posture = PostureTask(cost=POSTURE_COST)
    posture.set_target(theta0.copy())
    out = np.empty((t.size, theta0.size))
    out[0] = configuration.q
    for k in range(1, t.size):
        rotation = rotation_matrix(x[k, 3:]) if pose else np.eye(3)
        frame.set_target(pin.SE3(rotation, x[k, :3].copy()))
        dt = float(t[k] - t[k - 1])
        velocity = pink.solve_ik(configuration, [frame, posture], dt, solver="daqp")
        configuration.integrate_inplace(velocity, dt)
        out[k] = configuration.q
    return out


def pose_errors(arm: Arm, theta: np.ndarray, x: np.ndarray, pose: bool) -> dict[str, float]:
    position, angle = 0.0, 0.0
    for q, target in zip(theta, x, strict=True):
        p, R = arm.pose(q)
        position = max(position, float(np.linalg.norm(p - target[:3])))
        if pose:
            angle = max(angle, float(np.linalg.norm(rotation_vector(R @ rotation_matrix(target[3:]).T))))
    return {"max_position_error_m": position, "max_orientation_error_rad": angle if pose else None}


def drift(problem: Problem, t: np.ndarray, theta: np.ndarray) -> float | None:
    """The largest |q(end of lap k) - q(start)| over the laps (None for one lap)."""
    laps = problem.path.laps
    if laps < 2:
        return None
    ends = [int(np.argmin(np.abs(t - problem.path.lap_duration * k))) for k in range(1, laps + 1)]
    return float(max(np.max(np.abs(theta[i] - theta[0])) for i in ends))


def measure(name: str) -> list[dict[str, object]]:
    loaded = load_task(ROOT / "tasks" / f"{name}.yaml")
    problem = loaded.problem
    pose = problem.chain.m == 6
    arm = Arm(ROOT / "tasks" / "robots" / "panda.urdf", "panda_hand_tcp")
    run = plan(problem)  # warm: caches, the compiled kernel where `auto` takes it
    t = run.t
    x = problem.path.reference(t)[0]
    v = problem.path.reference(t)[1]
    theta0 = run.theta[0]
    position = x if pose else np.concatenate([x, np.zeros((len(x), 3))], axis=1)
    velocity = v if pose else np.concatenate([v, np.zeros((len(v), 3))], axis=1)
    center = theta0.copy()

    def centering(q: np.ndarray) -> np.ndarray:
        return 2.0 * (q - center)

    runs: dict[str, Any] = {}
    peers = ("xjac", "pink", "loop") if pose else ("xjac", "pink")
    times: dict[str, list[float]] = {peer: [] for peer in peers}
    for _ in range(REPEATS):
        times["xjac"].append(cpu(lambda: runs.__setitem__("xjac", plan(problem).theta)))
        times["pink"].append(cpu(lambda: runs.__setitem__("pink", pink_run(arm, theta0, t, position, pose))))
        if pose:
            times["loop"].append(cpu(lambda: runs.__setitem__("loop", loop(arm, theta0, t, x, velocity, centering))))
    medians = {key: statistics.median(value) for key, value in times.items()}
    rows = []
    for peer in peers:
        theta = runs[peer]
        row: dict[str, object] = {
            "task": name,
            "peer": peer,
            "samples": int(t.size),
            "cpu_s": medians[peer],
            "us_per_sample": 1e6 * medians[peer] / t.size,
            "over_xjac": medians[peer] / medians["xjac"],
            **pose_errors(arm, theta, position, pose),
            "drift_per_lap_rad": drift(problem, t, theta),
        }
        if peer == "xjac":
            row["max_abs_G_scaled"] = float(np.max(run.residual))
        else:
            row["max_posture_residual_rad"] = float(np.max(np.abs(theta - theta0)))
        rows.append(row)
    return rows


def main() -> None:
    for name in TASKS:
        for row in measure(name):
            print(json.dumps(row))
    print(json.dumps(machine()))


if __name__ == "__main__":
    main()
