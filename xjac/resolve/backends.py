"""The plan's backend for each of its constraints (numerics/backend.py), from its settings and size."""

from __future__ import annotations

from xjac.numerics.backend import Backend, backend_for
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint


def backend_of(problem: Problem, constraint: Constraint) -> Backend:
    """The backend `constraint` is planned and measured with in this plan (kept per constraint)."""
    return backend_for(problem.chain, constraint, problem.settings.kernel, problem.sample_count)
