"""The compiled backend: numba loops bound to one chain, constraint and row scale.

It answers what backend.Backend asks, sample by sample in compiled loops: kernel.py's for planar
chains and the constraints `kernel.encode` knows, spatial_kernel.py's for URDF chains with one
redundant freedom and the constraints `spatial_kernel.encode` knows; `compiled_for` says when a
plan uses it.
"""

from __future__ import annotations

import pickle
from dataclasses import dataclass
from typing import Any

import numpy as np

from xjac.arrays import FloatArray
from xjac.errors import ModelError
from xjac.kinematics.chain import Chain
from xjac.kinematics.linalg import robust_solve, sigma_min, sigma_min_J
from xjac.kinematics.model import ChainModel
from xjac.kinematics.spatial import SpatialChain
from xjac.numerics import kernel, spatial_kernel
from xjac.numerics.diagnostics import Diagnostics
from xjac.numerics.hermite import hermite

#: loading the cached kernels costs about 0.6 s a process (measured); on the bench's three-bar the
#: kernel saves about 4 us a sample against batched numpy, so it repays itself from about 150,000.
AUTO_SAMPLES = 150_000
#: on a URDF arm numpy costs 45-2,000 us a sample and the compiled kernel 13-175 (one core, in one
#: process: docs/speed.md): the plan of N samples costs fixed + N marginal on each, and the kernel
#: repays its load (0.65 s) from N = (0.65 + fixed_c - fixed_n) / (marginal_n - marginal_c). Measured
#: for a manipulability or clearance term: figure1_pose and panda_circle at any N (their trace is
#: cheaper by more than the load), panda_post from 430, figure1_cylinder from 1,200; for the light
#: ones (centering, limit margin, equality, a held joint): iiwa_arc from 4,300, panda_line and
#: panda_pose from about 20,000.
AUTO_SPATIAL_HEAVY = 500
AUTO_SPATIAL_LIGHT = 10_000
NEEDS_NUMBA = 'settings.kernel: "compiled" needs numba: pip install "xjac[fast]" (or kernel: numpy)'


def _floats(values: FloatArray) -> FloatArray:
    return np.ascontiguousarray(values, dtype=float)


@dataclass(frozen=True, eq=False)
class Compiled:
    """Compiled loops bound to one chain and constraint: a backend.Backend. `args` is the encoded
    chain, row scale and constraint as the loops take them; `m` the task's rows."""

    entries: dict[str, Any]
    args: tuple[Any, ...]
    m: int

    def warm(self) -> bool:
        """Whether numba's cache holds every entry point (else the first call compiles them: a
        minute or two, once). Read from numba's cache index files; True where numba hides them."""
        return all(_cached(dispatcher) for dispatcher in self.entries.values())

    def correct(
        self, theta: FloatArray, targets: FloatArray, goal: float, iterations: int, velocity: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray, Diagnostics | None]:
        """Newton per sample (numpy_backend.NumpyBackend.correct); with the reference velocity, also every
        sample's diagnostics at its converged configuration (as `diagnose` returns them), else None."""
        measure = velocity is not None
        theta, error, out = self.entries["correct"](
            self.args,
            _floats(theta),
            _floats(targets),
            _floats(np.zeros((0, self.m)) if velocity is None else velocity),
            measure,
            goal,
            iterations,
        )
        return theta, error, (Diagnostics(*out) if measure else None)

    def diagnose(self, theta: FloatArray, targets: FloatArray, velocity: FloatArray) -> Diagnostics:
        """Every sample's Diagnostics at the given configurations."""
        return Diagnostics(*self.entries["diagnose"](self.args, _floats(theta), _floats(targets), _floats(velocity)))

    def check(self, theta: FloatArray, targets: FloatArray) -> tuple[FloatArray, FloatArray]:
        """|f - x| and max_i |G_i| / scale_i per sample (the verdict's measures)."""
        return self.entries["check"](self.args, _floats(theta), _floats(targets))

    def solve(self, A: FloatArray, b: FloatArray) -> FloatArray:
        """linalg.robust_solve for one square system."""
        return self.entries["solve"](_floats(A), _floats(b))

    def node_measures(self, D: FloatArray, previous: FloatArray) -> tuple[FloatArray, float, float, float]:
        """Unit tangent, det J_e, sigma_min(J), sigma_min(J_e) of a continuation node (compiled for
        two task rows; numpy_backend's formula otherwise: a node is not a sample, few are made)."""
        if self.m == 2:
            tangent, det, s_j, s_e = self.entries["node_measures"](_floats(D), _floats(previous))
            return tangent, float(det), float(s_j), float(s_e)
        rhs = np.zeros(D.shape[1])
        rhs[-1] = 1.0
        tangent = robust_solve(np.vstack([D, previous]), rhs)
        tangent /= np.linalg.norm(tangent)
        J_e = D[:, :-1]
        return tangent, float(np.linalg.det(J_e)), float(sigma_min_J(J_e[: self.m])), float(sigma_min(J_e))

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
        return self.entries["system"](self.args, _floats(theta), _floats(target))


def _planar(chain: Chain, constraint: object, scale: FloatArray) -> tuple[tuple[Any, ...], Any] | None:
    code = kernel.encode(constraint, chain)
    if code is None or chain.orientation:  # the planar kernel's task is a planar tip alone
        return None
    args = (_floats(chain.links), _floats(scale), code.kind, code.codes, code.weights, code.ints, code.vectors)
    return args, kernel.load


def _spatial(chain: SpatialChain, constraint: object, scale: FloatArray) -> tuple[tuple[Any, ...], Any] | None:
    c = spatial_kernel.encode(constraint, chain)
    if c is None:
        return None
    args = (
        c.origins,
        c.axes,
        c.revolute,
        c.tip,
        c.pose,
        _floats(scale),
        c.kind,
        c.codes,
        c.weights,
        c.vectors,
        c.ints,
        c.value,
        c.solids,
        c.direction,
    )
    return args, spatial_kernel.load


def _cached(dispatcher: Any) -> bool:
    """False when numba's index for this function is missing or stale (stamped with another source
    file's time and size, as numba itself compares it); True otherwise, or where numba hides it."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    index, stamp = getattr(cache_file, "_index_path", None), getattr(cache_file, "_source_stamp", None)
    if not isinstance(index, str):
        return True
    try:
        with open(index, "rb") as stream:
            pickle.load(stream)  # numba's version
            found = pickle.loads(stream.read())[0]
    except FileNotFoundError:
        return False
    except Exception:  # an index numba itself would have to rebuild, or could read: not known
        return True
    return bool(found == stamp)


def auto_samples(chain: ChainModel, constraint: object) -> int:
    """From how many samples `auto` takes the compiled kernel for this constraint: AUTO_SAMPLES on
    a planar chain; on a URDF arm AUTO_SPATIAL_HEAVY where a manipulability or clearance term is
    in the criterion, AUTO_SPATIAL_LIGHT otherwise (the measured break-evens above)."""
    if not isinstance(chain, SpatialChain):
        return AUTO_SAMPLES
    encoded = spatial_kernel.encode(constraint, chain)
    heavy = (spatial_kernel.TERM_MANIPULABILITY, spatial_kernel.TERM_CLEARANCE)
    if encoded is not None and any(int(code) in heavy for code in encoded.codes):
        return AUTO_SPATIAL_HEAVY
    return AUTO_SPATIAL_LIGHT


def takes_compiled(chain: ChainModel, constraint: object, choice: str, samples: int) -> bool:
    """Whether settings.kernel (`choice`) and the plan's size ask for the compiled kernel."""
    if choice == "numpy":
        return False
    return choice == "compiled" or samples >= auto_samples(chain, constraint)


def compiled_for(
    chain: ChainModel, constraint: object, scale: FloatArray, choice: str, samples: int
) -> Compiled | None:
    """The compiled backend for this constraint when settings.kernel (`choice`) and the plan's size
    ask for it (takes_compiled) and a kernel knows the chain and constraint; None for the numpy
    backend. `compiled` without numba is a ModelError naming the extra."""
    if not takes_compiled(chain, constraint, choice, samples):
        return None
    if isinstance(chain, Chain):
        found = _planar(chain, constraint, scale)
    elif isinstance(chain, SpatialChain):
        found = _spatial(chain, constraint, scale)
    else:
        found = None
    if found is None:
        return None
    args, load = found
    entries = load()
    if entries is None:
        if choice == "compiled":
            raise ModelError(NEEDS_NUMBA)
        return None
    return Compiled(entries, args, chain.m)
