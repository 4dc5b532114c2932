"""Preimages of a tip point on a constraint (the sheets of Figure 5), and their labels.

For n = 3 the self-motion of a tip point x is a curve parametrized by the last link's direction
phi3: p2 = x - r3 (cos phi3, sin phi3), and links 1 and 2 reach p2 in two ways (elbow signs)
where |r1 - r2| <= |p2| <= r1 + r2. Sweeping phi3 finely on both elbow branches and refining
every sign change of G by Newton on [f - x; G] finds every preimage, not just the one Newton
reaches. (For n > 3 a multi-start Newton is used; it finds many solutions but cannot promise all.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from xjac.arrays import FloatArray, wrap
from xjac.kinematics.cache import Kinematics
from xjac.kinematics.chain import Chain
from xjac.redundancy.constraints import Constraint, JointEquality, Optimal, TipNormalThrough
from xjac.redundancy.projection import project, seeds
from xjac.singularities.measures import measures

SWEEP = 7200  # samples of phi3 per elbow branch
CONTINUUM = 256  # more sign changes or zeros of G than this along the sweep: a family of solutions


@dataclass(frozen=True, eq=False)
class Preimage:
    """One configuration with the tip at the point and G = 0."""

    joints: FloatArray
    sheet: str
    criterion: float | None
    extremum: str | None
    sigma_min_J: float
    sigma_min_Je: float


def sheet_label(constraint: Constraint, theta: FloatArray) -> str:
    """Figure 5's labels: I-IV by theta2 for joint_equality, A-D by (theta2, theta3) otherwise; for
    more than three joints the signs of theta2..thetan (such as "+-+").

    I: -pi <= theta2 <= -2pi/3, II: -2pi/3 <= theta2 <= 0, III: 0 <= theta2 <= 2pi/3,
    IV: 2pi/3 <= theta2 <= pi. A: theta2 <= 0, theta3 <= theta2; B: theta2 <= 0, theta3 >= theta2;
    C: theta2 >= 0, theta3 >= theta2; D: theta2 >= 0, theta3 <= theta2 (angles wrapped to (-pi, pi]).
    """
    t = wrap(np.asarray(theta, dtype=float))
    if t.size < 3:
        return ""
    if t.size > 3:  # beyond the paper's three-bar: the signs of theta2..thetan (elbow up/down each)
        return "".join("+" if v >= 0 else "-" for v in t[1:])
    t2, t3 = float(t[1]), float(t[2])
    if isinstance(constraint, JointEquality):
        edges = (-2 * np.pi / 3, 0.0, 2 * np.pi / 3)
        return ["I", "II", "III", "IV"][int(np.searchsorted(edges, t2))]
    if t2 <= 0:
        return "A" if t3 <= t2 else "B"
    return "C" if t3 >= t2 else "D"


def self_motion_curve(chain: Chain, tip: FloatArray, count: int = SWEEP) -> list[FloatArray]:
    """The self-motion of a three-bar with its tip at `tip`: up to two arrays (k, 3) of joints."""
    r1, r2, r3 = chain.links
    phi3 = np.linspace(-np.pi, np.pi, count, endpoint=False)
    p2 = tip - r3 * np.stack([np.cos(phi3), np.sin(phi3)], axis=-1)
    d2 = np.sum(p2 * p2, axis=-1)
    cos_t2 = (d2 - r1 * r1 - r2 * r2) / (2 * r1 * r2)
    ok = np.abs(cos_t2) <= 1.0
    branches = []
    for elbow in (1.0, -1.0):
        t2 = elbow * np.arccos(np.clip(cos_t2, -1.0, 1.0))
        t1 = np.arctan2(p2[:, 1], p2[:, 0]) - np.arctan2(r2 * np.sin(t2), r1 + r2 * np.cos(t2))
        theta = np.stack([t1, t2, phi3 - t1 - t2], axis=-1)
        branches.append((theta, ok))
    return [wrap(theta[ok]) for theta, ok in branches if np.any(ok)]


def _junction_guesses(chain: Chain, constraint: Constraint, tip: FloatArray, count: int = SWEEP) -> list[FloatArray]:
    """Guesses for roots of G next to a junction of the two elbow branches.

    Where links 1 and 2 are stretched or folded (|cos theta2| = 1) the two elbow branches meet, and
    the self-motion passes from one to the other; a root of G between the last samples of the two
    branches shows as a sign change *across* the junction, which neither branch's own sweep sees.
    """
    r1, r2, r3 = chain.links
    phi3 = np.linspace(-np.pi, np.pi, count, endpoint=False)
    p2 = tip - r3 * np.stack([np.cos(phi3), np.sin(phi3)], axis=-1)
    cos_t2 = (np.sum(p2 * p2, axis=-1) - r1 * r1 - r2 * r2) / (2 * r1 * r2)
    ok = np.abs(cos_t2) <= 1.0
    edges = np.flatnonzero(ok & ~np.roll(ok, -1)).tolist() + np.flatnonzero(ok & ~np.roll(ok, 1)).tolist()
    out = []
    for k in edges:
        pair = []
        for elbow in (1.0, -1.0):
            t2 = elbow * np.arccos(np.clip(cos_t2[k], -1.0, 1.0))
            t1 = np.arctan2(p2[k, 1], p2[k, 0]) - np.arctan2(r2 * np.sin(t2), r1 + r2 * np.cos(t2))
            pair.append(np.array([t1, t2, phi3[k] - t1 - t2]))
        G = constraint.value(Kinematics(chain, np.array(pair)))[:, 0]
        if np.sign(G[0]) != np.sign(G[1]):
            out += pair + [0.5 * (pair[0] + pair[1])]
    return out


def _roots(chain: Chain, constraint: Constraint, tip: FloatArray, tolerance: float) -> FloatArray:
    if chain.n != 3:
        found, error = project(chain, constraint, tip, seeds(chain.n, None), tolerance)
        return found[error <= tolerance]
    guesses = _junction_guesses(chain, constraint, tip)
    for curve in self_motion_curve(chain, tip):
        if isinstance(constraint, JointEquality):  # theta_i = theta_j a whole turn apart: one root
            i, j = constraint.joints
            curve = curve.copy()
            curve[:, j - 1] += 2.0 * np.pi * np.round((curve[:, i - 1] - curve[:, j - 1]) / (2.0 * np.pi))
        G = constraint.value(Kinematics(chain, curve))[:, 0]
        nxt = np.roll(np.arange(len(curve)), -1)
        step = np.max(np.abs(wrap(curve[nxt] - curve)), axis=-1)
        change = np.sign(G) != np.sign(G[nxt])
        for k in np.flatnonzero(change | (G == 0)):
            a, b = abs(G[k]), abs(G[nxt[k]])
            s = a / (a + b) if a + b > 0 else 0.0
            guesses.append(curve[k] + s * wrap(curve[nxt[k]] - curve[k]))
            if step[k] >= 0.5:
                # a long step: across a gap in the curve, or where the self-motion races past a
                # near-singular configuration (a root hides there: found by the atlas property
                # test at |x| = 0.999); Newton from both ends decides, and only true roots are kept
                guesses += [curve[k], curve[nxt[k]]]
    if not guesses:
        return np.zeros((0, 3))
    if len(guesses) > CONTINUUM + 8:  # G vanishes along the self-motion: a family, not isolated points
        raise Continuum(np.array(guesses)[:: max(1, len(guesses) // 8)][:8])
    found, error = project(chain, constraint, tip, np.array(guesses), tolerance)
    return found[error <= tolerance]


class Continuum(Exception):
    """The preimages form a one-parameter family (G = 0 along a stretch of the self-motion), not
    isolated points: e.g. the tip at the base, where theta1 is free. `examples` holds a few."""

    def __init__(self, examples: FloatArray) -> None:
        super().__init__("a one-parameter family of configurations")
        self.examples = examples


def preimages(chain: Chain, constraint: Constraint, tip: FloatArray, tolerance: float = 1e-10) -> list[Preimage]:
    """Every configuration with f(theta) = tip and G(theta) = 0, sorted by theta2.

    Raises Continuum when they form a family instead of isolated points.
    """
    found = wrap(_roots(chain, constraint, np.asarray(tip, dtype=float), tolerance))
    unique: list[FloatArray] = []
    for theta in found:
        if all(np.max(np.abs(wrap(theta - other))) > 1e-6 for other in unique):
            unique.append(theta)
    out = []
    for theta in sorted(unique, key=lambda t: (t[1], t[0])):
        kin = Kinematics(chain, theta)
        criterion, extremum = None, None
        if isinstance(constraint, Optimal):
            criterion = float(constraint.criterion.value(kin))
            extremum = constraint.extremum(kin) if chain.n > 2 else None
        out.append(
            Preimage(
                joints=theta,
                sheet=sheet_label(constraint, theta),
                criterion=criterion,
                extremum=extremum,
                sigma_min_J=float(measures(constraint, kin)["sigma_min_J"]),
                sigma_min_Je=float(measures(constraint, kin)["sigma_min_Je"]),
            )
        )
    return out


__all__ = ["Preimage", "TipNormalThrough", "preimages", "self_motion_curve", "sheet_label"]
