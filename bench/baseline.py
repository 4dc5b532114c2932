"""The loop a Python user writes today: explicit Euler on the gradient-projection law.

    theta' = pinv(J) x' + (I - pinv(J) J) grad g,   g = sin^2 theta_2 + sin^2 theta_3

with numpy, one step per output sample, no correction: the tip drifts off the path.
"""

from __future__ import annotations

import numpy as np


def three_bar_jacobian(theta: np.ndarray) -> np.ndarray:
    """J of the unit three-bar, written out as a user would."""
    a1 = theta[0]
    a2 = a1 + theta[1]
    a3 = a2 + theta[2]
    s1, s2, s3 = np.sin(a1), np.sin(a2), np.sin(a3)
    c1, c2, c3 = np.cos(a1), np.cos(a2), np.cos(a3)
    return np.array([[-s1 - s2 - s3, -s2 - s3, -s3], [c1 + c2 + c3, c2 + c3, c3]])


def three_bar_tip(theta: np.ndarray) -> np.ndarray:
    a = np.cumsum(theta)
    return np.array([np.cos(a).sum(), np.sin(a).sum()])


def euler_pinv_loop(theta0: np.ndarray, t: np.ndarray, x_dot: np.ndarray) -> np.ndarray:
    """theta at every time of t by explicit Euler; x_dot is the tip velocity at each time."""
    theta = theta0.astype(float).copy()
    out = np.empty((t.size, theta.size))
    out[0] = theta
    eye = np.eye(theta.size)
    for k in range(t.size - 1):
        J = three_bar_jacobian(theta)
        J_pinv = np.linalg.pinv(J)
        grad = np.array([0.0, np.sin(2 * theta[1]), np.sin(2 * theta[2])])
        theta = theta + (t[k + 1] - t[k]) * (J_pinv @ x_dot[k] + (eye - J_pinv @ J) @ grad)
        out[k + 1] = theta
    return out
