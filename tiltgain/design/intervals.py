"""The exact minimum gain of many rows of reference bounds at once (``no-rise``, ``below-demand``).

Same mathematics as :mod:`.optimiser`, row by row the same floating-point operations, applied
to all rows (vehicles × speeds, or all vehicles' bounds stacked) at once:

* ``no-rise`` and ``below-demand`` bound ``|n_a + K·n_b| <= c·ref`` with a constant reference,
  so α = |n_b|² >= 0 and every bound is an interval of K (or nothing). The admissible set of a
  row is the intersection ``[max(0, max r1), min(k_max, min r2)]``: a max and a min over the
  frequency axis, for every row at once (:func:`interval_range`).
* Rows with no admissible gain are bisected on the level c (:func:`~.optimiser.
  bisect_levels`), testing the same levels as the single-row path, so the answer is the same.
  Bounds that cannot bind are pruned on the way (:class:`_PrunedIntervals`): the admissible
  set shrinks with c, so every level still searched has its admissible gains inside
  [klo, khi], the set at the current upper level; the ratio of one bound is convex in K, so a
  bound whose ratio at both ends of [klo, khi] is below the lower level holds at every level
  still searched and is dropped. A floor under the minimax level (the largest of the bounds'
  own minima over [0, k_max]) prunes most bounds at the first step. After a dozen steps one or
  two bounds per row remain.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ..linear.param_set import FloatArray
from ..linear.rational import BoolArray, ComplexArray
from .optimiser import IntArray, bisect_levels

__all__ = ["level_free", "interval_range", "binding_bounds", "interval_bounds", "ratio",
           "batch_minimum_gain", "least_rise_gains", "centre_gain"]


def level_free(n_a: ComplexArray, n_b: ComplexArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """|n_b|², Re(n_a·conj(n_b)) and |n_a|²: the level-free parts of α, β, γ.

    Computed with the same numpy operations as :func:`tiltgain.design.optimiser._quadratic`,
    so that every row follows the single-row path bit for bit.
    """
    return np.abs(n_b) ** 2, (n_a * np.conj(n_b)).real, np.abs(n_a) ** 2


def interval_range(alpha: FloatArray, beta: FloatArray, na2: FloatArray, ref2: FloatArray,
                   level: FloatArray, k_max: float, k_min: float = 0.0,
                   ) -> tuple[FloatArray, FloatArray]:
    """[lo, hi] of the admissible gains of each row (lo > hi: empty), within [k_min, k_max].

    Parameters
    ----------
    alpha, beta, na2 : ndarray
        :func:`level_free` parts, shape (R, F).
    ref2 : ndarray
        Squared reference of each row, shape (R,).
    level : ndarray
        c of each row, shape (R,).
    """
    lo_r, hi_r, bad = _bound_intervals(alpha, beta, na2, ref2, level)
    lo = np.maximum(k_min, np.max(lo_r, axis=1))
    hi = np.minimum(k_max, np.min(hi_r, axis=1))
    return lo, np.where(np.any(bad, axis=1), -np.inf, hi)


def binding_bounds(alpha: FloatArray, beta: FloatArray, na2: FloatArray, ref2: FloatArray,
                   level: FloatArray, k_max: float) -> tuple[FloatArray, FloatArray, IntArray]:
    """:func:`interval_range` and, per row, the bounds that decide it: the columns of the
    largest lower end, of the smallest upper end and of a bound no gain meets (column 0 if
    none), shape (R, 3). An empty set stays empty on any set of columns holding these."""
    lo_r, hi_r, bad = _bound_intervals(alpha, beta, na2, ref2, level)
    i_lo, i_hi, i_bad = np.argmax(lo_r, axis=1), np.argmin(hi_r, axis=1), np.argmax(bad, axis=1)
    rows = np.arange(lo_r.shape[0])
    lo = np.maximum(0.0, lo_r[rows, i_lo])
    hi = np.minimum(k_max, hi_r[rows, i_hi])
    return lo, np.where(bad[rows, i_bad], -np.inf, hi), np.stack([i_lo, i_hi, i_bad], axis=1)


def _bound_intervals(alpha: FloatArray, beta: FloatArray, na2: FloatArray, ref2: FloatArray,
                     level: FloatArray) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Each bound's interval of gains [lo_r, hi_r] at the level (shape (R, F) each) and
    where no gain meets it."""
    c2 = level * level
    gamma = na2 - (c2 * ref2)[:, None]
    linear = alpha <= 0.0  # |α| <= 1e-12·scale with scale = α: only α = 0
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = beta * beta - alpha * gamma
        bad = np.where(linear, gamma > 0, disc < 0)
        root = np.sqrt(np.where(linear, 0.0, np.maximum(disc, 0.0)))
        q = -(beta + np.copysign(root, beta))
        r1 = q / alpha
        r2 = np.where(q != 0, gamma / q, 0.0)
    lo_r = np.where(linear, -np.inf, np.minimum(r1, r2))
    hi_r = np.where(linear, np.inf, np.maximum(r1, r2))
    return lo_r, hi_r, bad


def interval_bounds(n_a: ComplexArray, n_b: ComplexArray, ref: npt.ArrayLike,
                    level: npt.ArrayLike, k_max: float) -> tuple[FloatArray, BoolArray]:
    """The smallest admissible gain of many rows of reference bounds at once.

    Parameters
    ----------
    n_a, n_b : ndarray
        Complex, shape (R, F): ``H = n_a + K·n_b`` at F frequencies for R rows.
    ref : array_like
        The reference |H| may not exceed, shape (R,).
    level : array_like
        c of each row (> 0), shape (R,).
    k_max : float

    Returns
    -------
    gain : ndarray
        The smallest admissible K of each row (meaningless where not feasible), shape (R,).
    feasible : ndarray of bool
        Shape (R,).
    """
    alpha, beta, na2 = level_free(n_a, n_b)
    lo, hi = interval_range(alpha, beta, na2, np.abs(np.asarray(ref)) ** 2,
                            np.asarray(level, dtype=float), k_max)
    return lo, lo <= hi


def ratio(n_a: ComplexArray, n_b: ComplexArray, ref: npt.ArrayLike, gain: npt.ArrayLike,
          ) -> FloatArray:
    """|n_a + K·n_b|/ref per bound (a gain per row), with the single-row conventions."""
    h = n_a + np.asarray(gain)[:, None] * n_b
    num = np.abs(h)
    den = np.abs(np.asarray(ref))[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = num / den
    return np.asarray(np.where(den > 0, out, np.where(num > 0, np.inf, 1.0)))


def batch_minimum_gain(n_a: ComplexArray, n_b: ComplexArray, ref: FloatArray, tol_db: float,
                       k_max: float) -> tuple[FloatArray, BoolArray, FloatArray, IntArray]:
    """:func:`tiltgain.design.optimiser.minimum_gain` of reference bounds, for R rows at once.

    Parameters
    ----------
    n_a, n_b : ndarray
        Complex, shape (R, F).
    ref : ndarray
        Shape (R,), > 0.
    tol_db, k_max : float

    Returns
    -------
    gain, feasible, rise_db, rise_index : ndarray
        Shape (R,) each; where not feasible, the gain of least worst ratio.
    """
    R = n_a.shape[0]
    level = 10.0 ** (tol_db / 20.0)
    alpha, beta, na2 = level_free(n_a, n_b)
    ref2 = np.abs(ref) ** 2
    lo, hi = interval_range(alpha, beta, na2, ref2, np.full(R, level), k_max)
    gain, feasible = lo, lo <= hi
    bad = np.flatnonzero(~feasible)
    if bad.size:
        gain[bad] = least_rise_gains(n_a[bad], n_b[bad], ref[bad], alpha[bad], beta[bad],
                                     na2[bad], level, k_max)
    worst = ratio(n_a, n_b, ref, gain)
    index = np.argmax(worst, axis=1)
    with np.errstate(divide="ignore"):
        rise = 20.0 * np.log10(worst[np.arange(R), index])
    return gain, feasible, rise, index


def least_rise_gains(a: ComplexArray, b: ComplexArray, r: FloatArray, al: FloatArray,
                     be: FloatArray, na: FloatArray, level: float, k_max: float,
                     known: tuple[float, FloatArray, FloatArray] | None = None,
                     centre: bool = False) -> FloatArray:
    """The gain of least worst ratio of rows that have no admissible gain at ``level``: the
    smallest admissible gain at the least admissible level found, or with ``centre`` the
    middle of the admissible gains there (which, unlike the smallest, moves only as much as
    the level within the bisection's tolerance).

    ``known = (top, klo, khi)``: every row has the admissible gains [klo, khi] at the level
    ``top`` (> ``level``); the search starts from there (the minimax lies in [klo, khi]), and
    from the floor below instead of ``level`` (what the boundary search's K* needs: a row
    that just meets the criterion).
    """
    n = a.shape[0]
    r2 = np.abs(r) ** 2
    hi = (np.max(ratio(a, b, r, np.zeros(n)), axis=1) if known is None
          else np.full(n, known[0]))
    finite = np.isfinite(hi)
    # A floor under the minimax level: each bound alone cannot go below its own minimum over
    # [0, k_max] (at K = −β/α, clipped). Levels below it (less a margin far above rounding)
    # are inadmissible without a test, and bounds under it can be dropped at once. The levels
    # tested, and so the answer, stay those of the single-row path.
    with np.errstate(divide="ignore", invalid="ignore"):
        kstar = np.clip(np.where(al > 0, -be / al, 0.0), 0.0, float(k_max))
    floor = np.max(np.abs(a + kstar * b), axis=1) / np.abs(r)
    floor = np.where(np.isfinite(floor), floor * (1.0 - 1e-9), 0.0)
    test = _PrunedIntervals(a, b, r, al, be, na, r2, floor, np.flatnonzero(finite), level,
                            k_max)
    low = np.full(n, level)
    if known is not None:
        test.klo, test.khi = np.array(known[1], dtype=float), np.array(known[2], dtype=float)
        low = np.clip(floor, level, hi)
        test.lo = low.copy()
    top = bisect_levels(low, np.where(finite, hi, np.inf), test)
    top = np.where(finite, top, level)
    g, k2 = interval_range(al, be, na, r2, top, k_max)
    if centre:
        g = centre_gain(g, k2)
    return np.asarray(np.where((g <= k2) & finite, g, 0.0))


def centre_gain(lo: FloatArray, hi: FloatArray) -> FloatArray:
    """The least-rise gain picked from the admissible gains [lo, hi] at the least level the
    bisection found (lo > hi: none; lo is answered).

    That level is the minimax level to a relative :data:`~.optimiser.LEVEL_RTOL`, so every
    gain of [lo, hi] is a minimax gain to that tolerance. Inside the range, the middle: it
    moves only as much as the level within the tolerance. Where the set reaches K = 0 (lo
    clipped to exactly 0: every bound admits the gains down to 0), 0 exactly: the minimax
    gain on the range is 0 there (the worst ratio rises from it), the set is only as wide as
    the tolerance opens it, and its middle would be a number the tolerance alone sets (1e-15
    to 1e-9 rad/rad, written as such into the tables: docs/optimiser.md). The other end,
    k_max, keeps the middle (docs/optimiser.md says why).
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return np.asarray(np.where(lo <= hi, np.where(lo <= 0.0, 0.0, 0.5 * (lo + hi)), lo))


class _PrunedIntervals:
    """The admissibility test of :func:`least_rise_gains` on pruned bound sets.

    Holds ``klo``, ``khi`` (the admissible set at each row's current upper level) and the kept
    bounds as a flat list of (row, column) entries sorted by row, so that every row keeps
    exactly the bounds it needs; per-row results are ``reduceat`` reductions. Once dropped, a
    bound stays dropped: the lower level only rises and [klo, khi] only shrinks.
    """

    def __init__(self, a: ComplexArray, b: ComplexArray, r: FloatArray, al: FloatArray,
                 be: FloatArray, na: FloatArray, r2: FloatArray, floor: FloatArray,
                 active: IntArray, level: float, k_max: float):
        F = a.shape[1]
        self.r, self.r2, self.floor = r, r2, floor
        self.klo = np.zeros(a.shape[0])
        self.khi = np.full(a.shape[0], float(k_max))
        self.lo = np.full(a.shape[0], level)  # mirrors the bisection's lower levels
        self.rid = np.repeat(active, F)        # entry -> row
        col = np.tile(np.arange(F), active.size)
        self.fa, self.fb = a[self.rid, col], b[self.rid, col]
        self.fal, self.fbe, self.fna = al[self.rid, col], be[self.rid, col], na[self.rid, col]
        self.calls = 0

    def _keep(self, keep: BoolArray) -> None:
        self.rid = self.rid[keep]
        self.fa, self.fb = self.fa[keep], self.fb[keep]
        self.fal, self.fbe, self.fna = self.fal[keep], self.fbe[keep], self.fna[keep]

    def __call__(self, active: IntArray, mid: FloatArray) -> BoolArray:
        it, self.calls = self.calls, self.calls + 1
        is_active = np.zeros(self.klo.size, dtype=bool)
        is_active[active] = True
        if not np.all(is_active[self.rid]):
            self._keep(is_active[self.rid])
        prune = self.rid.size > 4 * active.size or it % 4 == 0
        if not prune and self.rid.size <= _SMALL:
            return self._few(active, mid)
        pos = np.searchsorted(active, self.rid)          # entry -> position in ``active``
        starts = np.flatnonzero(np.concatenate([[True], pos[1:] != pos[:-1]]))
        if prune:
            ref = np.abs(self.r[active])[pos]
            top = np.maximum(np.abs(self.fa + self.klo[active][pos] * self.fb),
                             np.abs(self.fa + self.khi[active][pos] * self.fb)) / ref
            best = np.maximum.reduceat(top, starts)
            need = (top >= np.maximum(self.lo[active], self.floor[active])[pos]) | (
                top == best[pos])
            self._keep(need)
            pos = pos[need]
            starts = np.flatnonzero(np.concatenate([[True], pos[1:] != pos[:-1]]))
        c2 = (mid * mid)[pos]
        gamma = self.fna - c2 * self.r2[active][pos]
        linear = self.fal <= 0.0
        with np.errstate(invalid="ignore", divide="ignore"):
            disc = self.fbe * self.fbe - self.fal * gamma
            bad = np.where(linear, gamma > 0, disc < 0)
            root = np.sqrt(np.where(linear, 0.0, np.maximum(disc, 0.0)))
            q = -(self.fbe + np.copysign(root, self.fbe))
            r1 = q / self.fal
            r2_ = np.where(q != 0, gamma / q, 0.0)
        lo_e = np.where(linear, -np.inf, np.minimum(r1, r2_))
        hi_e = np.where(linear, np.inf, np.maximum(r1, r2_))
        k1 = np.maximum(self.klo[active], np.maximum.reduceat(lo_e, starts))
        k2 = np.minimum(self.khi[active], np.minimum.reduceat(hi_e, starts))
        k2 = np.where(np.logical_or.reduceat(bad, starts), -np.inf, k2)
        ok = (k1 <= k2) & (mid >= self.floor[active])
        self.lo[active] = np.where(ok, self.lo[active], mid)
        self.klo[active] = np.where(ok, k1, self.klo[active])
        self.khi[active] = np.where(ok, k2, self.khi[active])
        return np.asarray(ok)

    def _few(self, active: IntArray, mid: FloatArray) -> BoolArray:
        """The level test of :meth:`__call__` in Python floats, for a few kept bounds.

        The same IEEE operations in the same order (numpy's NaN rules for minimum and
        maximum kept), so the same outcome bit for bit, without numpy's per-call cost.
        """
        level = dict(zip(active.tolist(), mid.tolist(), strict=True))
        lo_r: dict[int, float] = {}
        hi_r: dict[int, float] = {}
        bad_r: dict[int, bool] = {}
        for row, al, be, na in zip(self.rid.tolist(), self.fal.tolist(), self.fbe.tolist(),
                                   self.fna.tolist(), strict=True):
            c = level[row]
            gamma = na - (c * c) * float(self.r2[row])
            if al <= 0.0:
                bad, lo_e, hi_e = gamma > 0, -math.inf, math.inf
            else:
                disc = be * be - al * gamma
                bad = disc < 0
                root = math.sqrt(_max(disc, 0.0))
                q = -(be + math.copysign(root, be))
                r1 = q / al
                r2 = gamma / q if q != 0 else 0.0
                lo_e, hi_e = _min(r1, r2), _max(r1, r2)
            if row in lo_r:
                lo_r[row], hi_r[row] = _max(lo_r[row], lo_e), _min(hi_r[row], hi_e)
                bad_r[row] = bad_r[row] or bad
            else:
                lo_r[row], hi_r[row], bad_r[row] = lo_e, hi_e, bad
        ok = np.zeros(active.size, dtype=bool)
        for k, row in enumerate(active.tolist()):
            k1 = _max(float(self.klo[row]), lo_r[row])
            k2 = -math.inf if bad_r[row] else _min(float(self.khi[row]), hi_r[row])
            good = k1 <= k2 and level[row] >= float(self.floor[row])
            ok[k] = good
            if good:
                self.klo[row], self.khi[row] = k1, k2
            else:
                self.lo[row] = level[row]
        return ok


_SMALL = 64
"""Kept bounds below which the level test runs in Python floats (:meth:`_PrunedIntervals._few`)."""


def _max(a: float, b: float) -> float:
    """numpy.maximum of two floats (NaN propagates from either)."""
    return a if (a >= b or a != a) else b


def _min(a: float, b: float) -> float:
    """numpy.minimum of two floats (NaN propagates from either)."""
    return a if (a <= b or a != a) else b
