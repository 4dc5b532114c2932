"""The numpy backend: the per-sample numerics in batched numpy on any chain the chain interface
describes (planar or spatial) and any constraint (constraints.py, criteria.py, linalg.py).

It is the reference the compiled backend is tested against (tests/numerics/test_backends.py) and
the path every chain and constraint the kernel does not encode takes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.linalg import determinant, robust_solve, sigma_min, sigma_min_J
from xjac.kinematics.model import ChainModel
from xjac.numerics.diagnostics import Diagnostics
from xjac.numerics.hermite import hermite
from xjac.redundancy.constraints import Constraint, Optimal, extended_jacobian, residual


@dataclass(frozen=True, eq=False)
class NumpyBackend:
    """Batched numpy numerics for one chain, constraint and row scale (scale.py), shape (n,)."""

    chain: ChainModel
    constraint: Constraint
    scale: FloatArray

    def _F(self, kin: Kinematics, targets: FloatArray) -> FloatArray:
        """[f - x; G] / scale, shape (..., n)."""
        difference = self.chain.task_difference(kin.tip, targets)
        return np.concatenate([difference, self.constraint.value(kin)], axis=-1) / self.scale

    def _J_e(self, kin: Kinematics) -> FloatArray:
        """J_e with its rows divided by scale, shape (..., n, n)."""
        return extended_jacobian(self.constraint, kin) / self.scale[:, None]

    def _relative(self, kin: Kinematics) -> FloatArray:
        """max_i |G_i| / scale_i per sample (0 where the chain has no redundancy), shape (k,)."""
        G = self.constraint.value(kin)
        if not G.shape[-1]:
            return np.zeros(G.shape[:-1])
        return np.max(np.abs(G / self.scale[self.chain.m :]), axis=-1)

    def correct(
        self, theta: FloatArray, targets: FloatArray, goal: float, iterations: int, velocity: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, Diagnostics | None]:
        """Newton at fixed targets for every sample (k, n): theta, max |F| per sample and, given the
        reference velocity (k, m), every sample's Diagnostics at its converged configuration.

        The first iterations are chord steps with J_e from the prediction (the prediction is close,
        so they converge fast and save re-evaluating J_e); J_e is refreshed if a sample lags.
        """
        theta = theta.copy()
        error = np.full(len(theta), np.inf)
        J_e: FloatArray | None = None
        previous = error
        todo = np.arange(len(theta))
        for iteration in range(iterations):
            kin = Kinematics(self.chain, theta[todo])
            F = self._F(kin, targets[todo])
            error[todo] = np.abs(F).max(axis=-1)
            lagging = error[todo] >= goal
            if not np.any(lagging):
                break
            stalled = iteration > 0 and bool(np.any(error[todo] > 1e-3 * previous[todo]))
            if J_e is None or stalled or iteration >= 3:
                J_e = np.zeros((len(theta), theta.shape[1], theta.shape[1]))
                J_e[todo] = self._J_e(kin)
            todo, F = todo[lagging], F[lagging]
            step = robust_solve(J_e[todo], -F)
            size = np.linalg.norm(step, axis=-1, keepdims=True)
            theta[todo] += step * np.minimum(1.0, 0.5 / np.maximum(size, 1e-300))
            previous = error.copy()
        return theta, error, (None if velocity is None else self.diagnose(theta, targets, velocity))

    def diagnose(self, theta: FloatArray, targets: FloatArray, velocity: FloatArray) -> Diagnostics:
        """Every sample's Diagnostics at configurations theta (k, n), targets and x' (k, m)."""
        kin = Kinematics(self.chain, theta)
        J_e = self._J_e(kin)
        rhs = np.zeros(theta.shape)
        rhs[:, : self.chain.m] = velocity / self.chain.task_scale
        constraint = self.constraint
        criterion = constraint.criterion.value(kin) if isinstance(constraint, Optimal) else np.zeros(len(theta))
        return Diagnostics(
            theta_dot=robust_solve(J_e, rhs) if len(theta) else np.zeros(theta.shape),
            residual=residual(constraint, kin),
            criterion=criterion,
            sigma_min_J=sigma_min_J(J_e[:, : self.chain.m]),
            sigma_min_Je=sigma_min(J_e),
            det_Je=determinant(J_e),
            tip=kin.tip,
            tip_error=self.chain.task_error(kin.tip, targets),
            relative_residual=self._relative(kin),
        )

    def check(self, theta: FloatArray, targets: FloatArray) -> tuple[FloatArray, FloatArray]:
        """|f - x| and max_i |G_i| / scale_i per sample (the verdict's measures), shapes (k,)."""
        kin = Kinematics(self.chain, theta)
        return self.chain.task_error(kin.tip, targets), self._relative(kin)

    def system(self, theta: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
        """F (n,) and J_e (n, n), rows scaled, at one configuration theta (n,) and target (m,)."""
        kin = Kinematics(self.chain, theta)
        return self._F(kin, target), self._J_e(kin)

    def solve(self, A: FloatArray, b: FloatArray) -> FloatArray:
        """linalg.robust_solve for one square system."""
        return robust_solve(A, b)

    def node_measures(self, D: FloatArray, previous: FloatArray) -> tuple[FloatArray, float, float, float]:
        """Unit tangent of DH (n, n + 1) oriented along `previous`, det J_e, sigma_min(J) and
        sigma_min(J_e) of a continuation node."""
        rhs = np.zeros(D.shape[1])
        rhs[-1] = 1.0
        tangent = robust_solve(np.vstack([D, previous]), rhs)
        tangent /= np.linalg.norm(tangent)
        J_e = D[:, :-1]
        return tangent, float(np.linalg.det(J_e)), float(sigma_min_J(J_e[: self.chain.m])), float(sigma_min(J_e))

    def predict(
        self, knots: FloatArray, values: FloatArray, slopes: FloatArray, linear: np.ndarray, u: FloatArray
    ) -> FloatArray:
        """Hermite prediction between continuation nodes (hermite.py)."""
        return hermite(knots, values, slopes, linear, u)
