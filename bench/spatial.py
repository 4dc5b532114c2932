"""xjac on a 7-joint arm against the loop a Pinocchio user writes today, timed in one process.

(a) xjac: tasks/panda_line.yaml (Franka Panda from its URDF, the tool centre point along a line,
    joint centering by the extended Jacobian), planned at RATE samples/s, diagnostics included;
(b) the baseline: Pinocchio's frame Jacobian in an explicit Euler loop at the same samples,
    theta' = J^T (J J^T + lambda^2 I)^-1 x' + (I - J^+ J)(-grad g) (damped least squares plus the
    null-space gradient of the same criterion), from the same start.

Both follow the same reference at the same output samples. Reported: the median wall time of each
(REPEATS runs alternating), their ratio, and the tracking error and |(I - J^+ J) grad g| each
reaches (the baseline drifts off the path and never lands on the optimality condition; xjac holds
both to its tolerance), and the baseline once more with FINER Euler steps per sample: its error falls
only in proportion to the step while its time grows in proportion. Run: `python -m bench.spatial` (needs `pin`, in the test extras). Prints one
JSON object.
"""

from __future__ import annotations

import json
import os
import statistics
import time
from pathlib import Path

import numpy as np

from xjac.resolve.planner import plan
from xjac.task.entry import load_task

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 5
RATE = 1000.0
DAMPING = 1e-3
FINER = 10  # the baseline once more with this many Euler steps per output sample (one run)


def pinocchio_loop(urdf: Path, tip: str, theta0: np.ndarray, t: np.ndarray, x: np.ndarray, v: np.ndarray,
                   center: np.ndarray, width: np.ndarray) -> np.ndarray:  # fmt: skip
    """Explicit Euler on DLS + null-space descent of joint centering, with Pinocchio's Jacobian."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(tip)
    theta = theta0.copy()
    out = np.empty((t.size, theta.size))
    out[0] = theta
    eye3, eye = np.eye(3), np.eye(theta.size)
    for k in range(1, t.size):
        J = pin.computeFrameJacobian(model, data, theta, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        dls = J.T @ np.linalg.solve(J @ J.T + DAMPING**2 * eye3, v[k - 1])
        null = eye - np.linalg.pinv(J) @ J
        theta = theta + (t[k] - t[k - 1]) * (dls - null @ (2.0 * (theta - center) / width**2))
        out[k] = theta
    return out


def errors(urdf: Path, tip: str, theta: np.ndarray, x: np.ndarray, center: np.ndarray, width: np.ndarray) -> dict:
    """Largest tip error [m] and projected criterion gradient over the samples, by Pinocchio."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    frame = model.getFrameId(tip)
    tip_error, projected = 0.0, 0.0
    for q, target in zip(theta, x, strict=True):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        tip_error = max(tip_error, float(np.linalg.norm(data.oMf[frame].translation - target)))
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        null = np.eye(q.size) - np.linalg.pinv(J) @ J
        projected = max(projected, float(np.linalg.norm(null @ (2.0 * (q - center) / width**2))))
    return {"max_tip_error_m": tip_error, "max_projected_gradient": projected}


def main() -> None:
    from dataclasses import replace

    loaded = load_task(ROOT / "tasks" / "panda_line.yaml")
    problem = replace(loaded.problem, settings=replace(loaded.problem.settings, rate=RATE))
    criterion = problem.constraint.criterion  # type: ignore[attr-defined]
    urdf, tip = ROOT / "tasks" / "robots" / "panda.urdf", "panda_hand_tcp"
    run = plan(problem)
    t, x, v = run.t, *problem.path.reference(run.t)
    theta0 = run.theta[0]  # the same start: on the path and on G = 0
    ours, theirs = [], []
    for _ in range(REPEATS):
        begin = time.perf_counter()
        plan(problem)
        ours.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        baseline = pinocchio_loop(urdf, tip, theta0, t, x, v, criterion.center, criterion.width)
        theirs.append(time.perf_counter() - begin)
    a, b = statistics.median(ours), statistics.median(theirs)
    fine = np.linspace(0.0, float(t[-1]), FINER * (t.size - 1) + 1)  # the baseline with FINER steps a sample
    fine_x, fine_v = problem.path.reference(fine)
    begin = time.perf_counter()
    finer = pinocchio_loop(urdf, tip, theta0, fine, fine_x, fine_v, criterion.center, criterion.width)[::FINER]
    finer_s = time.perf_counter() - begin
    print(
        json.dumps(
            {
                "bench": "spatial_panda_line",
                "samples": int(t.size),
                "numba_threads": os.environ.get("NUMBA_NUM_THREADS", "all"),
                "load_average_1min": os.getloadavg()[0],
                "xjac_s": a,
                "pinocchio_dls_nullspace_euler_s": b,
                "baseline_over_xjac": b / a,
                "xjac": errors(urdf, tip, run.theta, x, criterion.center, criterion.width),
                "baseline": errors(urdf, tip, baseline, x, criterion.center, criterion.width),
                f"baseline_{FINER}x_steps_s": finer_s,
                f"baseline_{FINER}x_steps_over_xjac": finer_s / a,
                f"baseline_{FINER}x_steps": errors(urdf, tip, finer, x, criterion.center, criterion.width),
            }
        )
    )


if __name__ == "__main__":
    main()
