"""The ``monotone`` criterion's exact minimum gain without building all F(F−1)/2 pairs.

``monotone`` bounds every pair of grid frequencies f_i < f_j: ``|H(f_j)| <= c·|H(f_i)|`` with
``H = a + K·b`` (or, under the ``coupled`` tilt servo, ``H = (a + K·b)/(1 + K·e)``: each pair
bound is then ``|a_j + K·b_j|·|1 + K·e_i| <= c·|a_i + K·b_i|·|1 + K·e_j|``, quartic in K once
squared, solved exactly by :func:`~tiltgain.design.optimiser.smallest_from_quartic`).
:func:`monotone_gain` solves :func:`~tiltgain.design.optimiser.minimum_gain` on a subset of the
pair bounds (consecutive frequencies and a coarse grid of pairs at first), then checks the
candidate against every pair with a running extreme: at gain K the worst pair ending at f_j is
the one with the running minimum of |H| below it, so all pairs are checked in O(F). Violated
pairs are added and the subset solved again until none is violated. Each subset relaxes the full
problem, so a candidate that meets every pair is the full problem's answer (for an infeasible
row: the subset's minimax level is a lower bound of the full one, and the candidate attains it).
Memory is O(F + pairs used).

The rows of ``a`` and ``b`` are solved jointly: the gain meets every pair of every row (one
vehicle's response at one speed, or every vehicle of a robust schedule).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linear.param_set import FloatArray
from ..linear.rational import BoolArray, ComplexArray
from .optimiser import (
    Bounds,
    IntArray,
    bisect_levels,
    smallest_admissible_gain,
    smallest_from_quadratic,
)

__all__ = ["MonotoneGain", "FRACTIONAL_ADDED", "monotone_gain", "worst_pairs", "monotone_worst"]


@dataclass(frozen=True)
class MonotoneGain:
    """The answer of :func:`monotone_gain`.

    Attributes
    ----------
    gain : float
        The smallest Kδθ meeting every pair of every row [rad/rad], or where none does (and
        the least-rise gain was asked for) the one of least worst ratio; else 0.
    feasible : bool
    rise_db : float
        Worst pair ratio over all rows at ``gain`` [dB].
    row : int
        The row of the worst pair.
    rise_index : int
        Grid index j of the worst pair's higher frequency.
    """

    gain: float
    feasible: bool
    rise_db: float
    row: int
    rise_index: int


def _magnitude(a: ComplexArray, b: ComplexArray, gains: float | FloatArray,
               e: ComplexArray | None) -> FloatArray:
    """|H| at the gains: |a + K·b|, or |a + K·b|/|1 + K·e| (inf where 1 + K·e = 0)."""
    mag = np.abs(a + gains * b)
    if e is None:
        return mag
    den = np.abs(1.0 + gains * e)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, mag / den, np.inf)


def worst_pairs(a: ComplexArray, b: ComplexArray, gain: float, e: ComplexArray | None = None,
                ) -> tuple[FloatArray, IntArray]:
    """Worst pair ratio ending at each f_j (j >= 1) of every row at ``gain``, and its partner i.

    Returns arrays of shape (V, F − 1): ``|H(f_j)| / min_{i<j} |H(f_i)|`` (the conventions of
    :meth:`~tiltgain.design.optimiser.Bounds.ratio` where the minimum is 0) and that i.
    ``e``: the denominator's part ``H = (a + K·b)/(1 + K·e)`` (``coupled``), shape of ``a``.
    """
    mag = _magnitude(a, b, gain, e)
    run_min = np.minimum.accumulate(mag, axis=1)
    idx = np.arange(a.shape[1])
    arg = np.maximum.accumulate(np.where(mag == run_min, idx, 0), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(run_min[:, :-1] > 0, mag[:, 1:] / run_min[:, :-1],
                         np.where(mag[:, 1:] > 0, np.inf, 1.0))
    return ratio, arg[:, :-1]


def monotone_worst(a: ComplexArray, b: ComplexArray, gains: FloatArray,
                   e: ComplexArray | None = None) -> tuple[FloatArray, IntArray]:
    """The worst pair ratio [dB] of each row at its own gain, and its grid index j.

    Parameters
    ----------
    a, b : ndarray
        Complex, shape (R, F).
    gains : ndarray
        Shape (R,).
    e : ndarray, optional
        ``H = (a + K·b)/(1 + K·e)`` (``coupled``), shape (R, F).
    """
    R, F = a.shape
    if F < 2:
        return np.zeros(R), np.zeros(R, dtype=np.intp)
    mag = _magnitude(a, b, gains[:, None], e)
    run_min = np.minimum.accumulate(mag, axis=1)[:, :-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(run_min > 0, mag[:, 1:] / run_min, np.where(mag[:, 1:] > 0, np.inf,
                                                                      1.0))
    k = np.argmax(ratio, axis=1)
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(ratio[np.arange(R), k]), k + 1


FRACTIONAL_ADDED = 256
"""Violated pairs added per step under the ``coupled`` servo, the worst first (at least the
F − 1 a single row can have on the default grid of 232 frequencies)."""


class _Cached:
    """:func:`~tiltgain.design.optimiser.smallest_admissible_gain` with the level-free parts
    of α, β, γ computed once (the same floating-point operations, so the same results)."""

    def __init__(self, b: Bounds):
        self.nb2, self.db2 = np.abs(b.n_b) ** 2, np.abs(b.d_b) ** 2
        self.nab = (b.n_a * np.conj(b.n_b)).real
        self.dab = (b.d_a * np.conj(b.d_b)).real
        self.na2, self.da2 = np.abs(b.n_a) ** 2, np.abs(b.d_a) ** 2

    def smallest(self, level: float, k_max: float) -> float | None:
        c2 = level * level
        alpha = self.nb2 - c2 * self.db2
        beta = self.nab - c2 * self.dab
        gamma = self.na2 - c2 * self.da2
        scale = self.nb2 + c2 * self.db2
        return smallest_from_quadratic(alpha, beta, gamma, scale, k_max)

    def admissible(self, k_max: float) -> _Admissible:
        return _Admissible(self, k_max)


class _Fractional:
    """The same on quartic pair bounds (``coupled``): the exact solver as it is."""

    def __init__(self, b: Bounds):
        self.bounds = b

    def smallest(self, level: float, k_max: float) -> float | None:
        return smallest_admissible_gain(self.bounds, level, k_max)

    def admissible(self, k_max: float) -> _Admissible:
        return _Admissible(self, k_max)


class _Admissible:
    def __init__(self, cached: _Cached | _Fractional, k_max: float):
        self.cached, self.k_max = cached, k_max

    def __call__(self, _: IntArray, mid: FloatArray) -> BoolArray:
        return np.array([self.cached.smallest(float(mid[0]), self.k_max) is not None])


def monotone_gain(a: ComplexArray, b: ComplexArray, tol_db: float, k_max: float,
                  start: int = 16, least_rise: bool = True, e: ComplexArray | None = None,
                  ) -> MonotoneGain:
    """The smallest K with ``|H_v(f_j)| <= c·|H_v(f_i)|`` for every row v and pair i < j.

    Parameters
    ----------
    a, b : ndarray
        Complex ay/ayd parts ``H_v = a[v] + K·b[v]`` on the increasing grid, shape (V, F) (a
        single response may be given with shape (F,)).
    tol_db : float
        Allowed excess [dB]; c = 10^(tol/20).
    k_max : float
        Largest gain [rad/rad].
    start : int
        About how many grid points the first coarse subset of pairs spans.
    least_rise : bool
        Where no gain meets every pair: find the gain of least worst ratio (a bisection on
        the level); else answer gain 0, not feasible.
    e : ndarray, optional
        The denominator's part of ``H_v = (a[v] + K·b[v])/(1 + K·e[v])`` (the ``coupled``
        servo), shape of ``a``; default: H affine in K.

    Returns
    -------
    MonotoneGain
        As :func:`~tiltgain.design.optimiser.minimum_gain` on all pairs would give it.
    """
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    e = None if e is None else np.atleast_2d(e)
    V, F = a.shape
    if V == 0 or F < 2:
        return MonotoneGain(0.0, V > 0, 0.0, 0, 0)
    level = 10.0 ** (tol_db / 20.0)
    step = max(F // start, 1)
    coarse = [(i, j) for i in range(0, F, step) for j in range(i + step, F, step)]
    base = np.array(sorted({(i, i + 1) for i in range(F - 1)} | set(coarse)), dtype=np.int64)
    ratio0 = worst_pairs(a, b, 0.0, e)[0]
    hi0 = float(np.max(ratio0))
    # The rows whose pairs start the subset: all of them, or under coupled (quartic bounds,
    # whose solution costs far more per bound) the rows worst at K = 0 and at k_max, and then
    # at most FRACTIONAL_ADDED violated pairs per step, the worst first.
    first = (np.arange(V, dtype=np.int64) if e is None else np.unique(
        [np.argmax(np.max(ratio0, axis=1)),
         np.argmax(np.max(worst_pairs(a, b, float(k_max), e)[0], axis=1))]).astype(np.int64))
    vv = np.repeat(first, len(base))
    codes = np.unique((vv * F + np.tile(base[:, 0], first.size)) * F
                      + np.tile(base[:, 1], first.size))
    bracket = (level, hi0)   # of the least level; under coupled narrowed at every step
    while True:
        v, rest = np.divmod(codes, F * F)
        i, j = np.divmod(rest, F)
        sub: _Cached | _Fractional = (
            _Cached(Bounds(a[v, j], b[v, j], a[v, i], b[v, i], j)) if e is None
            else _Fractional(Bounds(a[v, j], b[v, j], a[v, i], b[v, i], j, e_b=e[v, i],
                                    f_b=e[v, j])))
        c = level
        found = sub.smallest(level, k_max)
        feasible = found is not None
        gain = 0.0 if found is None else found
        if not feasible:
            if not least_rise:
                ratio, _ = worst_pairs(a, b, 0.0, e)
                return _answer(ratio, 0.0, False)
            if not np.isfinite(hi0):
                gain, c = 0.0, np.inf
            else:
                c = float(bisect_levels(np.array([bracket[0]]), np.array([bracket[1]]),
                                        sub.admissible(k_max))[0])
                found = sub.smallest(c, k_max)
                gain = 0.0 if found is None else found
        ratio, partner = worst_pairs(a, b, gain, e)
        bad_v, bad_j = np.nonzero(ratio > c * (1.0 + 1e-12))
        if e is not None and bad_v.size > FRACTIONAL_ADDED:
            keep = np.argsort(-ratio[bad_v, bad_j], kind="stable")[:FRACTIONAL_ADDED]
            bad_v, bad_j = bad_v[keep], bad_j[keep]
        new = (bad_v.astype(np.int64) * F + partner[bad_v, bad_j]) * F + bad_j + 1
        new = np.setdiff1d(new, codes)
        if new.size == 0:
            return _answer(ratio, gain, feasible)
        top = float(np.max(ratio))
        if e is not None and not feasible and np.isfinite(c) and np.isfinite(top):
            # the larger subset's least level is at least this one's (each subset relaxes the
            # next), and every pair holds at this gain at the worst ratio there: a bracket
            bracket = (max(level, c * (1.0 - 1e-12)), top)
        codes = np.union1d(codes, new)


def _answer(ratio: FloatArray, gain: float, feasible: bool) -> MonotoneGain:
    k = int(np.argmax(ratio))
    with np.errstate(divide="ignore"):
        rise = float(20.0 * np.log10(ratio.flat[k]))
    row, j = divmod(k, ratio.shape[1])
    return MonotoneGain(gain, feasible, rise, row, j + 1)
