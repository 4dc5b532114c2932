"""The README's picture of a retimed plan: joint speeds against their limits, planned and retimed.

Run from the repository root (sample_runs/make.sh does): python sample_runs/plot_timing.py
"""

from __future__ import annotations

from dataclasses import replace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from xjac import load_task, plan  # noqa: E402

problem = load_task("tasks/switch_timed.yaml")
timed = plan(problem)
planned = plan(replace(problem, timing=None))
assert problem.timing is not None and problem.timing.max_joint_velocity is not None
limit = problem.timing.max_joint_velocity
figure, axes = plt.subplots(2, 1, figsize=(7.5, 4.6), sharey=True)
for ax, run, title in ((axes[0], planned, "planned"), (axes[1], timed, "retimed (toppra)")):
    for joint, style in zip(range(run.theta.shape[1]), ("-", "--", ":"), strict=False):
        ax.plot(run.t, run.theta_dot[:, joint], style, label=f"joint {joint + 1}")
    ax.axhline(limit[0], color="k", lw=0.8)
    ax.axhline(-limit[0], color="k", lw=0.8)
    ax.set_title(f"{title}: {run.t[-1]:.2f} s, peak {np.max(np.abs(run.theta_dot)):.2f} rad/s", fontsize=9)
    ax.set_ylabel("rad/s")
axes[0].set_ylim(-3.0, 3.0)
axes[1].set_xlabel("t [s]")
axes[0].legend(fontsize=8, ncol=3, loc="lower left")
figure.tight_layout()
figure.savefig("sample_runs/switch_timed_speeds.png", dpi=90)
