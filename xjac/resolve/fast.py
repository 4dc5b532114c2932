"""Which per-sample numerics a plan uses: the compiled kernel (redundancy/kernel.py) or batched numpy."""

from __future__ import annotations

from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint
from xjac.redundancy.kernel import Compiled, compiled_for
from xjac.redundancy.scale import cached_row_scale


def kernel_for(problem: Problem, constraint: Constraint) -> Compiled | None:
    """The compiled kernel for `constraint` in this plan, or None for the numpy path."""
    scale = cached_row_scale(problem.chain, constraint)
    return compiled_for(problem.chain, constraint, scale, problem.settings.kernel, problem.sample_count)
