"""The numerics backend seam: what the planner asks of the per-sample numerics, and which backend
answers it for one chain and constraint.

Two backends fill the `Backend` protocol: `NumpyBackend` (batched numpy, every chain and constraint;
the reference) and `Compiled` (numba loops: planar chains and the constraints kernel.encode knows, URDF arms' position and pose tasks and the constraints spatial_kernel.encode knows).
The planner asks `backend_for` once per chain and constraint and never branches on which it got.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from xjac.arrays import FloatArray
from xjac.kinematics.model import ChainModel
from xjac.numerics.compiled import compiled_for, takes_compiled
from xjac.numerics.diagnostics import Diagnostics
from xjac.numerics.numpy_backend import NumpyBackend
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.scale import cached_row_scale


class Backend(Protocol):
    """Per-sample numerics of H = [f(theta) - x; G(theta)] = 0 with rows divided by the row scale
    (scale.py). Shapes: theta (k, n), targets and velocities (k, m); one configuration in `system`."""

    def correct(
        self, theta: FloatArray, targets: FloatArray, goal: float, iterations: int, velocity: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, Diagnostics | None]:
        """Newton per sample to max |H| < goal: theta, max |H|, and with `velocity` the Diagnostics."""
        ...

    def diagnose(self, theta: FloatArray, targets: FloatArray, velocity: FloatArray) -> Diagnostics:
        """Every sample's Diagnostics (theta' = J_e^-1 [x'; 0], |G|, g, sigma_min, det J_e, f, |f - x|)."""
        ...

    def check(self, theta: FloatArray, targets: FloatArray) -> tuple[FloatArray, FloatArray]:
        """|f - x| and max_i |G_i| / scale_i per sample."""
        ...

    def system(self, theta: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
        """H (n,) and J_e (n, n) at one configuration."""
        ...

    def solve(self, A: FloatArray, b: FloatArray) -> FloatArray:
        """One square system, near-singular ones by damping (linalg.robust_solve)."""
        ...

    def node_measures(self, D: FloatArray, previous: FloatArray) -> tuple[FloatArray, float, float, float]:
        """A continuation node's unit tangent, det J_e, sigma_min(J), sigma_min(J_e) from DH (n, n + 1)."""
        ...

    def predict(
        self, knots: FloatArray, values: FloatArray, slopes: FloatArray, linear: np.ndarray, u: FloatArray
    ) -> FloatArray:
        """Hermite prediction of theta at u between continuation nodes (hermite.py)."""
        ...


_CACHE: dict[tuple[int, int, str, bool], tuple[ChainModel, object, Backend]] = {}


def backend_for(chain: ChainModel, constraint: Constraint, choice: str, samples: int) -> Backend:
    """The backend for `constraint` on `chain`: the compiled one when settings.kernel (`choice`) and
    the plan's size (`samples`) ask for it and the kernel knows the constraint, else numpy. Asked
    once per (chain, constraint, choice) and kept; `compiled` without numba is a ModelError."""
    key = (id(chain), id(constraint), choice, takes_compiled(chain, constraint, choice, samples))
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is chain and hit[1] is constraint:
        return hit[2]
    scale = cached_row_scale(chain, constraint)
    found: Backend | None = compiled_for(chain, constraint, scale, choice, samples)
    if found is None:
        found = NumpyBackend(chain, constraint, scale)
    if len(_CACHE) > 256:
        _CACHE.clear()
    _CACHE[key] = (chain, constraint, found)
    return found
