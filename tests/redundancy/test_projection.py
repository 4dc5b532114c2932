"""projection.py: the one Newton projection lands on f = x, G = 0 wherever a nearby solution exists."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings

from tests.conftest import UNIT3, configurations
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import fk
from xjac.redundancy.constraints import JointEquality
from xjac.redundancy.projection import project, seeds, start_residual

EQUAL = JointEquality((2, 3))


@settings(max_examples=80, deadline=None)
@given(configurations(3))
def test_projection_from_near_a_solution_lands_on_it(theta: np.ndarray) -> None:
    solution = theta[0].copy()
    solution[2] = solution[1]  # on G = 0
    x = fk(UNIT3, solution)
    found, error = project(UNIT3, EQUAL, x, solution + 0.01, 1e-10)
    assert np.all(np.isfinite(found))
    if abs(np.sin(solution[1])) > 0.1:  # away from where the constrained arm is singular
        assert error < 1e-10
        assert np.max(np.abs(start_residual(UNIT3, EQUAL, x, found))) < 1e-10
        assert abs(float(EQUAL.value(Kinematics(UNIT3, found))[0])) < 1e-9


def test_the_multi_start_finds_a_preimage_of_a_reachable_point() -> None:
    x = np.array([1.2, 0.9])
    found, error = project(UNIT3, EQUAL, x, seeds(3, None), 1e-10)
    good = found[error < 1e-10]
    assert len(good) > 0
    assert np.allclose(fk(UNIT3, good), x, atol=1e-12)
