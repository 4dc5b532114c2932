"""sampling.py: the Hermite prediction passes through the nodes, and Newton lands on the branch."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import UNIT3
from xjac.kinematics.cache import Kinematics
from xjac.numerics.backend import backend_for
from xjac.numerics.kernel import available
from xjac.paths import Line
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.criteria import Sin2
from xjac.redundancy.projection import project
from xjac.resolve.branch.continuation import Branch, start_node, trace
from xjac.resolve.branch.sampling import NEWTON_GOAL, correct, predict

SIN2 = Optimal(Sin2(), "maximize")


BACKENDS = ["numpy", "compiled"] if available() else ["numpy"]


def _traced(choice: str = "numpy") -> tuple[Branch, list]:
    start, end = np.array([2.0, 0.5]), np.array([0.5, 2.0])
    branch = Branch(UNIT3, SIN2, Line(start, end), backend_for(UNIT3, SIN2, choice, 1))
    theta, _ = project(UNIT3, SIN2, start, np.array([-0.7, 1.0, 1.0]), 1e-10)
    return branch, trace(branch, start_node(branch, theta, 0.0), 1e-3, True).nodes


@pytest.mark.parametrize("choice", BACKENDS)
def test_prediction_interpolates_the_nodes_exactly(choice: str) -> None:
    branch, nodes = _traced(choice)
    knots = np.array([node.u for node in nodes])
    assert np.allclose(
        predict(nodes, knots, branch.numerics), np.array([node.theta for node in nodes]), atol=1e-14, rtol=0
    )


@pytest.mark.parametrize("choice", BACKENDS)
def test_correction_lands_every_sample_on_the_branch(choice: str) -> None:
    branch, nodes = _traced(choice)
    u = np.linspace(0.0, 1.0, 1001)
    theta, error = correct(branch, predict(nodes, u, branch.numerics), u)
    assert np.all(error < NEWTON_GOAL)
    H = branch.residual(Kinematics(UNIT3, theta), u)
    assert np.max(np.abs(H)) < NEWTON_GOAL
    # the prediction was already close: the Hermite cubic is accurate between nodes
    assert np.max(np.abs(theta - predict(nodes, u, branch.numerics))) < 1e-3
