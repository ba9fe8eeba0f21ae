"""The smallest gain common to many vehicles' bounds at one speed (robust schedules).

Each vehicle's admissible set of Kδθ is given by its bounds (:mod:`.optimiser`); the set of
gains admissible for all vehicles is their intersection, which is the admissible set of the
union of all bounds. :func:`common_gain` solves the stacked reference bounds of the affine
closed loop (eq 57, eq 56) exactly, block by block; :func:`common_monotone_gain` the pair bounds
of all vehicles with the one pair-subset solver of :mod:`.monotone`;
:func:`common_fractional_gain` the reference bounds of the ``coupled`` servo, whose closed loop
is linear-fractional in Kδθ and whose steady state, under the nominal demand gains every
vehicle runs, moves with Kδθ (one quartic per vehicle and frequency).
"""

from __future__ import annotations

import numpy as np

from ..linear.param_set import FloatArray
from ..linear.rational import BoolArray, ComplexArray
from .intervals import batch_minimum_gain, interval_range, level_free
from .monotone import monotone_gain
from .optimiser import Bounds, IntArray, bisect_levels, smallest_admissible_gain
from .rowsolve import Rows

__all__ = ["common_gain", "common_monotone_gain", "fractional_bounds", "common_fractional_gain",
           "worst_at"]


def common_gain(a: ComplexArray, b: ComplexArray, tol_db: float, k_max: float,
                rows: int = 256) -> tuple[float, bool, float, int]:
    """The smallest K meeting ``|a + K·b| <= c`` for every row and column, c = 10^(tol/20).

    The union of all the bounds, i.e. the intersection of the rows' admissible sets, solved
    exactly without holding the solver's work arrays for all of them at once: the interval
    of each block of rows is intersected with the others'. When the intersection is empty,
    the bounds that cannot bind at the minimax level are dropped first (those whose largest
    ratio on [0, k_max] is below the largest of the bounds' own minima, which is a lower
    bound of that level; the solver then tests the same levels with the same outcome) and
    :func:`~tiltgain.design.intervals.batch_minimum_gain` runs on the rest.

    Parameters
    ----------
    a, b : ndarray
        Complex, shape (V, F): one row per vehicle (already divided by its reference).
    tol_db, k_max : float
    rows : int
        Rows per block.

    Returns
    -------
    (gain, feasible, rise_db, row)
        ``row``: the row whose bound is the worst at ``gain``.
    """
    V, F = a.shape
    if V == 0:
        return 0.0, False, 0.0, 0
    level = 10.0 ** (tol_db / 20.0)
    one = np.ones(1)
    blocks = [slice(i, min(i + rows, V)) for i in range(0, V, rows)]
    lo, hi = 0.0, float(k_max)
    for blk in blocks:
        al, be, na = (x.reshape(1, -1) for x in level_free(a[blk], b[blk]))
        k1, k2 = interval_range(al, be, na, one, np.full(1, level), float(k_max))
        lo, hi = max(lo, float(k1[0])), min(hi, float(k2[0]))
    if lo <= hi:
        gain, feasible = lo, True
    else:
        floor = 0.0
        for blk in blocks:
            al, be, _ = level_free(a[blk], b[blk])
            with np.errstate(divide="ignore", invalid="ignore"):
                kstar = np.clip(np.where(al > 0, -be / al, 0.0), 0.0, float(k_max))
            floor = max(floor, float(np.max(np.abs(a[blk] + kstar * b[blk]))))
        floor *= 1.0 - 1e-9
        keep = []
        for blk in blocks:
            top = np.maximum(np.abs(a[blk]), np.abs(a[blk] + float(k_max) * b[blk]))
            keep.append(np.flatnonzero(top.reshape(-1) >= floor) + blk.start * F)
        ids = np.concatenate(keep)
        g, _, _, _ = batch_minimum_gain(a.reshape(-1)[ids][None, :], b.reshape(-1)[ids][None, :],
                                        one, tol_db, k_max)
        gain, feasible = float(g[0]), False
    worst, row = -1.0, 0
    for blk in blocks:
        ratio = np.abs(a[blk] + gain * b[blk])
        k = int(np.argmax(ratio))
        if ratio.flat[k] > worst:
            worst, row = float(ratio.flat[k]), blk.start + k // F
    with np.errstate(divide="ignore"):
        rise = float(20.0 * np.log10(worst))
    return gain, feasible, rise, row


def common_monotone_gain(a: ComplexArray, b: ComplexArray, tol_db: float, k_max: float,
                         e: ComplexArray | None = None) -> tuple[float, bool, float, int]:
    """The smallest K for which ``|H_v(f_j)| <= c·|H_v(f_i)|`` for every vehicle v and every
    pair f_i < f_j, with ``H_v = a[v] + K·b[v]`` (or ``(a[v] + K·b[v])/(1 + K·e[v])`` under
    the ``coupled`` servo; the ``monotone`` criterion of all rows).

    Returns
    -------
    (gain, feasible, rise_db, row)
    """
    m = monotone_gain(a, b, tol_db, k_max, start=8, e=e)
    return m.gain, m.feasible, m.rise_db, m.row


def fractional_bounds(rows: Rows, criterion: str, use: IntArray) -> Bounds:
    """The reference bounds of the rows ``use`` of a ``coupled`` closed loop, flattened
    row-major (bound ``v·F + f`` is row ``use[v]`` at frequency f).

    ``no-rise``: ``|a + K·b|/|1 + K·c| <= level·|s0 + K·s1|/|1 + K·s2|``, the reference the
    row's own steady state at K (quartic form, exact also where it does not move);
    ``below-demand``: ``|a + K·b| <= level·|1 + K·c|``.
    """
    if rows.c is None or rows.steady_parts is None:
        raise ValueError("fractional_bounds needs a coupled closed loop")
    a, b, c = rows.a[use], rows.b[use], rows.c[use]
    F = a.shape[1]
    index = np.tile(np.arange(F), use.size)
    if criterion == "below-demand":
        return Bounds(a.reshape(-1), b.reshape(-1), np.ones(a.size, dtype=complex),
                      c.reshape(-1), index)
    if criterion != "no-rise":
        raise ValueError(f"not a reference criterion: {criterion!r}")
    s1, s2 = (np.asarray(x, dtype=float)[use] for x in rows.steady_parts)

    def per_row(x: FloatArray) -> ComplexArray:
        return np.repeat(x.astype(complex), F)

    return Bounds(a.reshape(-1), b.reshape(-1), per_row(rows.steady[use]), per_row(s1), index,
                  e_b=per_row(s2), f_b=c.reshape(-1))


def _take(b: Bounds, codes: IntArray) -> Bounds:
    return Bounds(b.n_a[codes], b.n_b[codes], b.d_a[codes], b.d_b[codes], b.index[codes],
                  e_b=None if b.e_b is None else b.e_b[codes],
                  f_b=None if b.f_b is None else b.f_b[codes])


def _worst(ratio: FloatArray, level: float, limit: int) -> IntArray:
    """The bounds (flat indices) of the ``limit`` vehicles most over ``level``: each one's worst."""
    rows, F = ratio.shape
    worst = np.argmax(ratio, axis=1)
    top = ratio[np.arange(rows), worst]
    over = np.flatnonzero(top > level)
    if over.size > limit:
        over = over[np.argsort(-top[over], kind="stable")[:limit]]
    return np.asarray(np.sort(over * F + worst[over]), dtype=np.intp)


def common_fractional_gain(bounds: Bounds, rows: int, tol_db: float, k_max: float,
                           limit: int = 32) -> tuple[float, bool, float, int]:
    """The smallest K meeting every bound of ``rows`` vehicles (:func:`fractional_bounds`).

    Solved exactly on a subset of the bounds (at first the worst bound at K = 0 and at k_max of
    the ``limit`` vehicles most over the level there) with
    :func:`~.optimiser.smallest_admissible_gain`; the candidate is checked against every bound,
    the worst violated bound of each of the ``limit`` vehicles most over it is added and the
    subset solved again, until none is violated. Each subset relaxes the whole problem, so a
    candidate that meets every bound is its answer. Where no gain is admissible the least level
    at which one is (:func:`~.optimiser.bisect_levels` on the subset) gives the gain of least
    worst excess over all vehicles, by the same argument. As :func:`~.monotone.monotone_gain`
    does for pairs.

    Parameters
    ----------
    bounds : Bounds
        ``rows`` × F bounds, row-major.
    rows : int
    tol_db, k_max : float
    limit : int
        Vehicles whose worst bound joins the subset per step (the subset stays small: its
        solution costs in proportion to it, the check against all bounds in proportion to all).

    Returns
    -------
    (gain, feasible, rise_db, row)
        ``row``: the vehicle (0..rows−1) whose bound is the worst at ``gain``.
    """
    if rows == 0:
        return 0.0, False, 0.0, 0
    level = 10.0 ** (tol_db / 20.0)
    F = bounds.n_a.size // rows
    r0 = bounds.ratio(0.0).reshape(rows, F)
    r1 = bounds.ratio(float(k_max)).reshape(rows, F)
    codes = np.unique(np.concatenate([_worst(r0, level, limit), _worst(r1, level, limit)]))
    hi0 = float(np.max(r0))
    while True:
        sub = _take(bounds, codes)
        found = smallest_admissible_gain(sub, level, k_max)
        feasible, c = found is not None, level
        gain = 0.0 if found is None else found
        if not feasible:
            if not np.isfinite(hi0):
                c = np.inf
            else:
                def admissible(_: IntArray, mid: FloatArray, sub: Bounds = sub) -> BoolArray:
                    return np.array([smallest_admissible_gain(sub, float(mid[0]), k_max)
                                     is not None])

                c = float(bisect_levels(np.array([level]), np.array([hi0]), admissible)[0])
                found = smallest_admissible_gain(sub, c, k_max)
                gain = 0.0 if found is None else found
        ratio = bounds.ratio(gain).reshape(rows, F)
        new = np.setdiff1d(_worst(ratio, c * (1.0 + 1e-12), limit), codes)
        if new.size == 0:
            k = int(np.argmax(ratio))
            with np.errstate(divide="ignore"):
                rise = float(20.0 * np.log10(ratio.flat[k]))
            return gain, feasible, rise, k // F
        codes = np.union1d(codes, new)


def worst_at(a: ComplexArray, b: ComplexArray, gain: float, monotone: bool,
             e: ComplexArray | None = None) -> tuple[float, int]:
    """The worst ratio [dB] over every vehicle's bounds at ``gain``, and its row.

    Parameters
    ----------
    a, b : ndarray
        Complex, shape (V, F), each row divided by its reference (as :func:`common_gain`).
    gain : float
        Kδθ [rad/rad].
    monotone : bool
        Pair bounds |H(f_j)| <= c·|H(f_i)|, f_i < f_j (else |H| <= c).
    e : ndarray, optional
        ``H = (a + K·b)/(1 + K·e)`` (``coupled``, monotone only: the reference criteria of
        the coupled servo are :func:`common_fractional_gain`'s).
    """
    mag = np.abs(a + gain * b)
    if e is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            mag = mag / np.abs(1.0 + gain * e)
    if monotone:
        run_min = np.minimum.accumulate(mag, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            mag = np.where(run_min[:, :-1] > 0, mag[:, 1:] / run_min[:, :-1],
                           np.where(mag[:, 1:] > 0, np.inf, 1.0))
    k = int(np.argmax(mag))
    with np.errstate(divide="ignore"):
        return float(20.0 * np.log10(mag.flat[k])), k // mag.shape[1]
