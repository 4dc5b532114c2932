"""Row scales are a property of the task's allowed configurations (issue 35).

The scale of a constraint's rows is the median gradient norm over 32 fixed probes; they are drawn
inside the box the constraint's barrier confines the joints to. Over random URDF arms and random
criteria (limit margins, centering, manipulability, sums of them) every scale is finite and
positive, and within a decade of the same median taken over 2,000 independent allowed
configurations: the 32 probes measure what the plan will meet. On 89ac4f7 the probes ignored the
limits and the Panda's margin scale was 1.2e16 (kept below)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import TASKS
from tests.kinematics.test_spatial import random_urdfs
from xjac.kinematics.cache import Kinematics
from xjac.redundancy import criteria as K
from xjac.redundancy.constraints import Optimal
from xjac.redundancy.scale import allowed_box, constraint_scale, row_scale
from xjac.task.urdf_read import read_urdf


def _independent_median(chain: object, constraint: Optimal, seed: int) -> np.ndarray:
    low, high = allowed_box(constraint, chain.n)  # type: ignore[attr-defined]
    theta = np.random.default_rng(seed).uniform(low, high, (2000, chain.n))  # type: ignore[attr-defined]
    rows = constraint.jacobian(Kinematics(chain, theta))  # type: ignore[arg-type]
    return np.median(np.linalg.norm(rows, axis=-1), axis=0)


def _criterion(kind: str, limits: np.ndarray) -> K.Criterion:
    bounded = np.all(np.isfinite(limits), axis=1)
    center = np.where(bounded, np.where(bounded[:, None], limits, 0.0).mean(axis=1), 0.0)
    width = np.where(bounded, 0.5 * np.where(bounded[:, None], limits[:, 1:] - limits[:, :1], 0.0)[:, 0], np.pi)
    margin = K.JointLimitMargin(limits[:, 0], limits[:, 1])
    centering = K.JointCentering(center, np.maximum(width, 1e-9))
    return {
        "margin": margin,
        "centering": centering,
        "margin+centering": K.WeightedSum(((1.0, margin), (0.5, centering))),
        "manipulability-margin": K.WeightedSum(((1.0, K.Manipulability()), (-0.1, margin))),
    }[kind]


def test_the_panda_limit_margin_scale_is_the_ranges_not_the_floors() -> None:
    arm = read_urdf(TASKS / "robots" / "panda.urdf", "panda_hand_tcp")
    constraint = Optimal(K.JointLimitMargin(arm.limits[:, 0], arm.limits[:, 1]), "minimize")
    scale = row_scale(arm.chain, constraint)
    assert np.all(np.isfinite(scale)) and scale.max() < 1e3  # was 1.24e16 with probes in [-pi, pi]
    np.testing.assert_allclose(scale[3:], _independent_median(arm.chain, constraint, 7), rtol=0.9)
    low, high = allowed_box(constraint, arm.chain.n)
    np.testing.assert_array_equal(np.stack([low, high], axis=1), arm.limits)


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(
    drawn=random_urdfs(),
    kind=st.sampled_from(["margin", "centering", "margin+centering", "manipulability-margin"]),
    seed=st.integers(0, 2**16),
)
def test_row_scales_are_those_of_the_allowed_configurations(drawn: tuple[str, int], kind: str, seed: int) -> None:
    text, moving = drawn
    arm = read_urdf(Path("random.urdf"), "tip", raw=text.encode())
    if arm.chain.redundancy < 1:
        return  # no spare freedom: no constraint rows to scale
    constraint = Optimal(_criterion(kind, arm.limits), "minimize")
    with np.errstate(over="raise", divide="raise", invalid="raise"):  # underflow of subnormal origins is harmless
        scale = constraint_scale(arm.chain, constraint)
    assert np.all(np.isfinite(scale)) and np.all(scale > 0)
    reference = _independent_median(arm.chain, constraint, seed)
    measurable = reference > 1e-9  # a component no allowed configuration moves falls back to 1
    ratio = scale[measurable] / reference[measurable]
    assert np.all((ratio > 0.1) & (ratio < 10.0)), (kind, ratio)
