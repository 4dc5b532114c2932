"""roots.py against scipy.optimize on random functions: the same trial points in the same order."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq, minimize_scalar

from xjac.roots import brent_minimize, brent_root


def recorded(f):  # noqa: ANN001, ANN202
    calls: list[float] = []

    def g(x: float) -> float:
        calls.append(float(x))
        return float(f(x))

    return g, calls


coefficients = st.lists(st.floats(-3, 3, allow_nan=False), min_size=2, max_size=5)


@settings(max_examples=300, deadline=None)
@given(coefficients, st.floats(0.01, 2.0), st.sampled_from([1e-14, 1e-10, 1e-6]))
def test_brent_root_takes_scipys_steps(c: list[float], span: float, xtol: float) -> None:
    def f(x: float) -> float:
        return math.tanh(sum(a * x**k for k, a in enumerate(c))) + 0.1 * math.sin(7 * x)

    if np.sign(f(-span)) == np.sign(f(span)) or f(-span) == 0 or f(span) == 0:
        with pytest.raises(ValueError):
            brentq(f, -span, span, xtol=xtol)
        if f(-span) != 0 and f(span) != 0:
            with pytest.raises(ValueError):
                brent_root(f, -span, span, xtol=xtol)
        return
    ours, our_calls = recorded(f)
    theirs, their_calls = recorded(f)
    x = brent_root(ours, -span, span, xtol=xtol)
    y = brentq(theirs, -span, span, xtol=xtol, maxiter=100)
    assert our_calls == their_calls
    assert x == y
    assert abs(x) <= span


@settings(max_examples=300, deadline=None)
@given(coefficients, st.floats(-2, 0), st.floats(0.001, 3), st.sampled_from([1e-12, 1e-8, 1e-5]))
def test_brent_minimize_takes_scipys_steps(c: list[float], low: float, width: float, xatol: float) -> None:
    def f(x: float) -> float:
        return abs(sum(a * x**k for k, a in enumerate(c))) + math.cos(3 * x)

    ours, our_calls = recorded(f)
    theirs, their_calls = recorded(f)
    x = brent_minimize(ours, low, low + width, xatol=xatol)
    y = minimize_scalar(theirs, bounds=(low, low + width), method="bounded", options={"xatol": xatol}).x
    assert our_calls == their_calls
    assert x == y
    assert low <= x <= low + width


def test_root_at_an_end_and_bad_bounds() -> None:
    assert brent_root(lambda x: x, 0.0, 1.0, xtol=1e-12) == 0.0
    assert brent_root(lambda x: x - 1.0, 0.0, 1.0, xtol=1e-12) == 1.0
    assert brent_root(lambda x: x * x - 2.0, 0.0, 2.0, xtol=1e-15) == pytest.approx(math.sqrt(2.0), abs=1e-14)
    with pytest.raises(ValueError):
        brent_minimize(lambda x: x, 1.0, 0.0, xatol=1e-6)
    with pytest.raises(ValueError):
        brent_minimize(lambda x: x, 0.0, math.inf, xatol=1e-6)
