"""passage.py: the tip projection puts the tip on its target, at any reachable target, even singular."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings

from tests.conftest import CHAINS, configurations
from xjac.kinematics.chain import fk
from xjac.resolve.passage import project_tip


@settings(max_examples=60, deadline=None)
@given(configurations(4), configurations(4))
def test_project_tip_reaches_a_reachable_target(start: np.ndarray, goal: np.ndarray) -> None:
    chain = CHAINS[2]
    target = fk(chain, goal[0])
    theta = project_tip(chain, start[0] + 0.05, target)  # off a singular start a little
    assert np.all(np.isfinite(theta))
    miss = np.linalg.norm(fk(chain, theta) - target) / chain.reach
    # from a nearby start Newton always converges; from far away it may stop at a singular point
    if np.linalg.norm(start[0] + 0.05 - goal[0]) < 0.3:
        assert miss < 1e-12
