"""The plan's backend for each of its constraints (numerics/backend.py), from its settings and size."""

from __future__ import annotations

from xjac.numerics.backend import Backend, backend_for
from xjac.numerics.compiled import Compiled
from xjac.problem import Problem
from xjac.redundancy.constraints import Constraint


def backend_of(problem: Problem, constraint: Constraint) -> Backend:
    """The backend `constraint` is planned and measured with in this plan (kept per constraint)."""
    return backend_for(problem.chain, constraint, problem.settings.kernel, problem.sample_count)


def compiling(problem: Problem) -> bool:
    """Whether planning will first compile a kernel (numba's cache is cold for one it uses): the
    plan command says so, since that takes a minute or two, once."""
    for constraint in problem.constraints.values():
        found = backend_of(problem, constraint)
        if isinstance(found, Compiled) and not found.warm():
            return True
    return False
