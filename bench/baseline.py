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


def three_bar_hessian(theta: np.ndarray) -> np.ndarray:
    """d J[a, j] / d theta_k = -(p_3 - p_max(j,k))_a for the unit three-bar, shape (2, 3, 3)."""
    a = np.cumsum(theta)
    p = np.vstack([[0.0, 0.0], np.cumsum(np.column_stack([np.cos(a), np.sin(a)]), axis=0)])
    lever = p[3] - p[:3]
    index = np.maximum.outer(np.arange(3), np.arange(3))
    return -np.moveaxis(lever[index], -1, 0)


def sin2_condition(theta: np.ndarray) -> tuple[float, np.ndarray]:
    """G = c . grad g with c = J_1 x J_2 (the null direction of J, unnormalized: same zero set) and
    its gradient, for g = sin^2 theta_2 + sin^2 theta_3, written out as a careful user would."""
    J, H = three_bar_jacobian(theta), three_bar_hessian(theta)
    c = np.cross(J[0], J[1])
    grad = np.array([0.0, np.sin(2 * theta[1]), np.sin(2 * theta[2])])
    hess = np.diag([0.0, 2 * np.cos(2 * theta[1]), 2 * np.cos(2 * theta[2])])
    dc = np.cross(H[0].T, J[1]) + np.cross(J[0], H[1].T)  # row k: d c / d theta_k
    return float(c @ grad), dc @ grad + hess @ c


def solve_ivp_extended(theta0: np.ndarray, t: np.ndarray, reference) -> np.ndarray:  # noqa: ANN001
    """What a careful user writes: theta' = J_e^-1 [x'; 0] by scipy's DOP853 at rtol = atol = 1e-13,
    dense output at the sample times (`reference(time) -> x'` is the tip velocity)."""
    from scipy.integrate import solve_ivp

    def rate(time: float, theta: np.ndarray) -> np.ndarray:
        _, dG = sin2_condition(theta)
        J_e = np.vstack([three_bar_jacobian(theta), dG])
        return np.linalg.solve(J_e, np.append(reference(time), 0.0))

    done = solve_ivp(rate, (t[0], t[-1]), theta0, method="DOP853", t_eval=t, rtol=1e-13, atol=1e-13)
    return done.y.T
