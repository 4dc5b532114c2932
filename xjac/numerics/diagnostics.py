"""The per-sample measures every backend returns, as one named value."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from xjac.arrays import FloatArray


class Diagnostics(NamedTuple):
    """What a backend measures per sample at given configurations (k samples): the numbers the Run
    carries, named instead of a bare tuple."""

    theta_dot: FloatArray  # (k, n) theta' = J_e^-1 [x'; 0] [rad/s]
    residual: FloatArray  # (k,) |G|
    criterion: FloatArray  # (k,) g (0 without a criterion)
    sigma_min_J: FloatArray  # (k,) units-free
    sigma_min_Je: FloatArray  # (k,) units-free (J_e rows scaled)
    det_Je: FloatArray  # (k,) of the scaled J_e
    tip: FloatArray  # (k, m) the task's forward kinematics f(theta)
    tip_error: FloatArray  # (k,) |f - x|
    relative_residual: FloatArray  # (k,) max_i |G_i| / scale_i

    def taken(self, keep: int | np.ndarray) -> Diagnostics:
        """The first `keep` samples (an int), or those a boolean mask selects."""
        if isinstance(keep, int):
            return Diagnostics(*(part[:keep] for part in self))
        return Diagnostics(*(part[keep] for part in self))

    @staticmethod
    def joined(parts: list[Diagnostics]) -> Diagnostics:
        """Chunks of samples end to end."""
        return Diagnostics(*(np.concatenate([part[i] for part in parts]) for i in range(len(Diagnostics._fields))))
