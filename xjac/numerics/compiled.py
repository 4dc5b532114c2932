"""The compiled backend: kernel.py's numba loops bound to one chain, constraint and row scale.

It answers what backend.Backend asks, sample by sample in compiled loops, for the planar chains and
the constraints `kernel.encode` knows; `compiled_for` says when a plan uses it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.kinematics.chain import Chain
from xjac.kinematics.model import ChainModel
from xjac.numerics.diagnostics import Diagnostics
from xjac.numerics.hermite import hermite
from xjac.numerics.kernel import Encoded, encode, load

#: loading the cached kernels costs about 0.6 s a process (measured); on the bench's three-bar the
#: kernel saves about 4 us a sample against batched numpy, so it repays itself from about 150,000.
AUTO_SAMPLES = 150_000


def _floats(values: FloatArray) -> FloatArray:
    return np.ascontiguousarray(values, dtype=float)


@dataclass(frozen=True, eq=False)
class Compiled:
    """The compiled kernel bound to one chain, constraint and row scale: a backend.Backend."""

    entries: dict[str, Any]
    code: Encoded
    links: FloatArray
    scale: FloatArray

    def _args(self) -> tuple[Any, ...]:
        """The constraint as the kernel functions take it: (links, scale, kind, codes, weights, ints, vectors)."""
        c = self.code
        return (self.links, self.scale, c.kind, c.codes, c.weights, c.ints, c.vectors)

    def correct(
        self, theta: FloatArray, targets: FloatArray, goal: float, iterations: int, velocity: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, Diagnostics | None]:
        """Newton per sample (numpy_backend.NumpyBackend.correct); with the reference velocity, also every sample's
        diagnostics at its converged configuration (as `diagnose` returns them), else None."""
        measure = velocity is not None
        theta, error, out = self.entries["correct"](
            self._args(),
            _floats(theta),
            _floats(targets),
            _floats(np.zeros((0, 2)) if velocity is None else velocity),
            measure,
            goal,
            iterations,
        )
        return theta, error, (Diagnostics(*out) if measure else None)

    def diagnose(self, theta: FloatArray, targets: FloatArray, velocity: FloatArray) -> Diagnostics:
        """Every sample's Diagnostics at the given configurations."""
        return Diagnostics(*self.entries["diagnose"](self._args(), _floats(theta), _floats(targets), _floats(velocity)))

    def check(self, theta: FloatArray, targets: FloatArray) -> tuple[FloatArray, FloatArray]:
        """|f - x| and max_i |G_i| / scale_i per sample (the verdict's measures)."""
        return self.entries["check"](self._args(), _floats(theta), _floats(targets))

    def solve(self, A: FloatArray, b: FloatArray) -> FloatArray:
        """linalg.robust_solve for one square system."""
        return self.entries["solve"](_floats(A), _floats(b))

    def node_measures(self, D: FloatArray, previous: FloatArray) -> tuple[FloatArray, float, float, float]:
        """Unit tangent, det J_e, sigma_min(J), sigma_min(J_e) of a continuation node."""
        tangent, det, s_j, s_e = self.entries["node_measures"](_floats(D), _floats(previous))
        return tangent, float(det), float(s_j), float(s_e)

    def predict(
        self, knots: FloatArray, values: FloatArray, slopes: FloatArray, linear: np.ndarray, u: FloatArray
    ) -> FloatArray:
        """Hermite prediction between continuation nodes (hermite.py; the compiled interval search
        assumes sorted knots, so knots that turn back at a fold take the numpy formula)."""
        if not bool(np.all(np.diff(knots) >= 0)):
            return hermite(knots, values, slopes, linear, u)
        return self.entries["predict"](
            _floats(knots),
            _floats(values),
            _floats(slopes),
            np.ascontiguousarray(linear, dtype=np.bool_),
            _floats(u),
        )

    def system(self, theta: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
        """F (n,) and J_e (n, n), rows scaled, at one configuration."""
        return self.entries["system"](self._args(), _floats(theta), _floats(target))


def compiled_for(
    chain: ChainModel, constraint: object, scale: FloatArray, choice: str, samples: int
) -> Compiled | None:
    """The kernel for this constraint when settings.kernel (`choice`) and the plan's size ask for it
    and the kernel knows the constraint; None for the numpy path. `compiled` without numba is a
    ModelError naming the extra."""
    if choice == "numpy" or (choice == "auto" and samples < AUTO_SAMPLES):
        return None
    if not isinstance(chain, Chain) or chain.orientation:  # the kernel's task is a planar tip alone
        return None
    code = encode(constraint, chain)
    if code is None:
        return None
    entries = load()
    if entries is None:
        if choice == "compiled":
            raise ModelError('settings.kernel: "compiled" needs numba: pip install "xjac[fast]" (or kernel: numpy)')
        return None
    return Compiled(
        entries, code, np.ascontiguousarray(chain.links, dtype=float), np.ascontiguousarray(scale, dtype=float)
    )
