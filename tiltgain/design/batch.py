"""The exact minimum-gain sweep vectorised over vehicles × speeds (one numpy pass).

Same mathematics as :mod:`tiltgain.design.optimiser`, row by row the same floating-point
operations, applied to all (vehicle, speed) rows at once:

* ``no-rise`` and ``below-demand`` bound ``|n_a + K·n_b| <= c·ref`` with a constant reference,
  so α = |n_b|² >= 0 and every bound is an interval of K (or nothing). The admissible set of a
  row is the intersection ``[max(0, max r1), min(k_max, min r2)]``: a max and a min over the
  frequency axis, for every row at once.
* Rows with no admissible gain are bisected on the level c, all rows of all blocks in one
  loop, testing the same levels as the scalar path (each row stops when its own bracket is
  closed), so the answer is the scalar path's. Bounds that cannot bind are pruned on the way:
  the admissible set shrinks with c, so every level still searched has its admissible gains
  inside [klo, khi], the set at the current upper level; the ratio of one bound is convex in
  K, so a bound whose ratio at both ends of [klo, khi] is below the lower level holds at
  every level still searched and is dropped. A floor under the minimax level (the largest of
  the bounds' own minima over [0, k_max]) prunes most bounds at the first step. After a
  dozen steps one or two bounds per row remain.
* ``monotone`` (pair bounds) goes row by row through :func:`monotone_gain`, which works on a
  growing subset of the pairs and checks each candidate against all pairs with a running
  extreme (O(F) memory instead of O(F²)).

The result is a :class:`BatchSweep` of arrays; :func:`batch_sweep` takes a Config and a
:class:`~tiltgain.linear.batch.ParamSet`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import Config
from ..linear.batch import BatchResponse, ParamSet, batch_response
from .optimiser import Bounds, GainChoice, smallest_from_quadratic
from .sweep import frequency_grid

__all__ = ["BatchSweep", "STATUS", "POLICY_NONE", "hold_anchors", "batch_sweep",
           "batch_minimum_gain", "interval_bounds", "monotone_gain"]

STATUS = ("ok", "infeasible", "unstable", "held", "least-rise")
"""Status codes of :attr:`BatchSweep.status`: index into this tuple. ``ok``, ``held``,
``least-rise`` and ``infeasible`` as in :data:`tiltgain.design.sweep.STATUSES` (the
``sweep.infeasible`` policy applied as :func:`tiltgain.design.sweep.apply_policy` does);
``unstable``: the linear model is unstable (the scalar path raises ModelError)."""

POLICY_NONE = "none"
"""``policy`` of :func:`batch_sweep` that leaves the optimiser's rows undecided: status
``infeasible`` with the least-rise gain (what :func:`~tiltgain.design.sweep.evaluate_row`
returns before the policy)."""


@dataclass(frozen=True)
class BatchSweep:
    """Minimum gains of N vehicles at S speeds.

    Attributes
    ----------
    speeds : ndarray
        [m/s], shape (S,).
    freq_hz : ndarray
        Criterion grid [Hz], shape (F,).
    K_dtheta : ndarray
        Chosen Kδθ [rad/rad], shape (N, S); 0 where unstable.
    status : ndarray of int
        Index into :data:`STATUS`, shape (N, S): as the scalar sweep decides the rows where no
        gain meets the criterion (or the steady-state ay/ayd <= 0) by ``sweep.infeasible``.
    criterion_excess_db : ndarray
        Worst ratio of the criterion at the chosen gain [dB], shape (N, S).
    rise_index : ndarray of int
        Grid index where it occurs, shape (N, S).
    K_delta_d, K_theta_d, ay_steady : ndarray
        Shape (N, S), as in :class:`~tiltgain.design.sweep.ScheduleRow`.
    dfz_peak_dtc, dfz_peak : ndarray
        Peak |ΔFz/ayd| over the grid of the paper's DTC (kinematic law, Kδθ = 0, as the
        scalar sweep's ``dfz_peak_dtc``) and at the chosen gain [N/(m/s²)], shape (N, S);
        NaN-free (0 where unstable).
    """

    speeds: np.ndarray
    freq_hz: np.ndarray
    K_dtheta: np.ndarray
    status: np.ndarray
    criterion_excess_db: np.ndarray
    rise_index: np.ndarray
    K_delta_d: np.ndarray
    K_theta_d: np.ndarray
    ay_steady: np.ndarray
    dfz_peak_dtc: np.ndarray
    dfz_peak: np.ndarray

    def status_text(self) -> np.ndarray:
        """Status as strings, shape (N, S)."""
        return np.asarray(STATUS, dtype=object)[self.status]


def _coefficients(n_a: np.ndarray, n_b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|n_b|², Re(n_a·conj(n_b)) and |n_a|²: the level-free parts of α, β, γ.

    Computed with the same numpy operations as :func:`tiltgain.design.optimiser._quadratic`,
    so that every row follows the scalar path bit for bit.
    """
    return np.abs(n_b) ** 2, (n_a * np.conj(n_b)).real, np.abs(n_a) ** 2


def _interval_solve(alpha, beta, na2, ref2, level, k_max, k_min=0.0):
    """Admissible interval of rows of interval bounds at ``level``, within [k_min, k_max].

    Returns its lower end (the smallest admissible gain) and whether it is non-empty.
    """
    lo, hi = _interval_range(alpha, beta, na2, ref2, level, k_max, k_min)
    return lo, lo <= hi


def _interval_range(alpha, beta, na2, ref2, level, k_max, k_min=0.0):
    """[lo, hi] of the admissible gains of each row (lo > hi: empty)."""
    c2 = level * level
    gamma = na2 - (c2 * ref2)[:, None]
    linear = alpha <= 0.0  # |α| <= 1e-12·scale with scale = α: only α = 0
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = beta * beta - alpha * gamma
        bad = np.any(np.where(linear, gamma > 0, disc < 0), axis=1)
        root = np.sqrt(np.where(linear, 0.0, np.maximum(disc, 0.0)))
        q = -(beta + np.copysign(root, beta))
        r1 = q / alpha
        r2 = np.where(q != 0, gamma / q, 0.0)
    lo_r = np.where(linear, -np.inf, np.minimum(r1, r2))
    hi_r = np.where(linear, np.inf, np.maximum(r1, r2))
    lo = np.maximum(k_min, np.max(lo_r, axis=1))
    hi = np.minimum(k_max, np.min(hi_r, axis=1))
    return lo, np.where(bad, -np.inf, hi)


def interval_bounds(n_a: np.ndarray, n_b: np.ndarray, ref: np.ndarray, level: np.ndarray,
                    k_max: float) -> tuple[np.ndarray, np.ndarray]:
    """The smallest admissible gain of many rows of reference bounds at once.

    Parameters
    ----------
    n_a, n_b : ndarray
        Complex, shape (R, F): ``H = n_a + K·n_b`` at F frequencies for R rows.
    ref : ndarray
        The reference |H| may not exceed, shape (R,).
    level : ndarray
        c of each row (> 0), shape (R,).
    k_max : float

    Returns
    -------
    gain : ndarray
        The smallest admissible K of each row (meaningless where not feasible), shape (R,).
    feasible : ndarray of bool
        Shape (R,).
    """
    alpha, beta, na2 = _coefficients(n_a, n_b)
    return _interval_solve(alpha, beta, na2, np.abs(ref) ** 2, np.asarray(level), k_max)


def _ratio(n_a, n_b, ref, gain):
    """|n_a + K·n_b|/ref per bound (rows of K), with the scalar path's conventions."""
    h = n_a + gain[:, None] * n_b
    num = np.abs(h)
    den = np.abs(ref)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = num / den
    return np.where(den > 0, out, np.where(num > 0, np.inf, 1.0))


def batch_minimum_gain(n_a: np.ndarray, n_b: np.ndarray, ref: np.ndarray, tol_db: float,
                       k_max: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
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
        Shape (R,) each.
    """
    R = n_a.shape[0]
    level = 10.0 ** (tol_db / 20.0)
    alpha, beta, na2 = _coefficients(n_a, n_b)
    ref2 = np.abs(ref) ** 2
    gain, feasible = _interval_solve(alpha, beta, na2, ref2, np.full(R, level), k_max)
    bad = np.flatnonzero(~feasible)
    if bad.size:
        al, be, na, r2 = alpha[bad], beta[bad], na2[bad], ref2[bad]
        a, b, r = n_a[bad], n_b[bad], ref[bad]
        at0 = _ratio(a, b, r, np.zeros(bad.size))
        hi = np.max(at0, axis=1)
        finite = np.isfinite(hi)
        lo = np.full(bad.size, level)
        # The admissible set shrinks with the level: every level still searched has its
        # admissible gains inside [klo, khi], the set at the current upper level. A bound whose
        # ratio stays below the lower level on [klo, khi] (convex in K: check both ends) holds
        # there at every level searched, and is dropped; the rest are solved within [klo, khi].
        # A floor under the minimax level: each bound alone cannot go below its own minimum
        # over [0, k_max] (at K = −β/α, clipped). Levels below it (less a margin far above
        # rounding) are inadmissible without a test, and bounds under it can be dropped at
        # once. The levels tested, and so the answer, stay those of the scalar path.
        with np.errstate(divide="ignore", invalid="ignore"):
            kstar = np.clip(np.where(al > 0, -be / al, 0.0), 0.0, float(k_max))
        floor = np.max(np.abs(a + kstar * b), axis=1) / np.abs(r)
        floor = np.where(np.isfinite(floor), floor * (1.0 - 1e-9), 0.0)
        klo = np.zeros(bad.size)
        khi = np.full(bad.size, float(k_max))
        active = np.flatnonzero(finite)
        _bisect_pruned(a, b, r, al, be, na, r2, lo, hi, klo, khi, floor, active, k_max)
        g_bad, ok = _interval_solve(al, be, na, r2, hi, k_max)
        gain[bad] = np.where(ok & finite, g_bad, 0.0)
    ratio = _ratio(n_a, n_b, ref, gain)
    index = np.argmax(ratio, axis=1)
    worst = ratio[np.arange(R), index]
    with np.errstate(divide="ignore"):
        rise = 20.0 * np.log10(worst)
    return gain, feasible, rise, index


def _bisect_pruned(a, b, r, al, be, na, r2, lo, hi, klo, khi, floor, active, k_max):
    """The scalar path's bisection on the level for many rows, on pruned bound sets.

    Updates ``lo``, ``hi``, ``klo``, ``khi`` in place (indexed by row). The kept bounds are a
    flat list of (row, column) entries sorted by row, so that every row keeps exactly the
    bounds it needs; per-row results are ``reduceat`` reductions. Once dropped, a bound stays
    dropped: the lower level only rises and [klo, khi] only shrinks.
    """
    F = a.shape[1]
    prow = np.repeat(np.arange(active.size), F)  # entry -> position in ``active``
    pcol = np.tile(np.arange(F), active.size)
    rid = active[prow]
    fa, fb = a[rid, pcol], b[rid, pcol]
    fal, fbe, fna = al[rid, pcol], be[rid, pcol], na[rid, pcol]
    for it in range(200):
        done = hi[active] <= lo[active] * (1.0 + 1e-13)
        if np.any(done):
            keep_row = ~done
            if not np.any(keep_row):
                return
            renum = np.cumsum(keep_row) - 1
            keep = keep_row[prow]
            prow, fa, fb, fal, fbe, fna = (renum[prow[keep]], fa[keep], fb[keep], fal[keep],
                                           fbe[keep], fna[keep])
            active = active[keep_row]
        starts = np.flatnonzero(np.concatenate([[True], prow[1:] != prow[:-1]]))
        if prow.size > 4 * active.size or it % 4 == 0:
            ref = np.abs(r[active])[prow]
            top = np.maximum(np.abs(fa + klo[active][prow] * fb),
                             np.abs(fa + khi[active][prow] * fb)) / ref
            best = np.maximum.reduceat(top, starts)
            need = (top >= np.maximum(lo[active], floor[active])[prow]) | (top == best[prow])
            prow, fa, fb, fal, fbe, fna = (prow[need], fa[need], fb[need], fal[need],
                                           fbe[need], fna[need])
            starts = np.flatnonzero(np.concatenate([[True], prow[1:] != prow[:-1]]))
        mid = np.sqrt(lo[active] * hi[active])
        c2 = (mid * mid)[prow]
        gamma = fna - c2 * r2[active][prow]
        linear = fal <= 0.0
        with np.errstate(invalid="ignore", divide="ignore"):
            disc = fbe * fbe - fal * gamma
            bad = np.where(linear, gamma > 0, disc < 0)
            root = np.sqrt(np.where(linear, 0.0, np.maximum(disc, 0.0)))
            q = -(fbe + np.copysign(root, fbe))
            r1 = q / fal
            r2_ = np.where(q != 0, gamma / q, 0.0)
        lo_e = np.where(linear, -np.inf, np.minimum(r1, r2_))
        hi_e = np.where(linear, np.inf, np.maximum(r1, r2_))
        k1 = np.maximum(klo[active], np.maximum.reduceat(lo_e, starts))
        k2 = np.minimum(khi[active], np.minimum.reduceat(hi_e, starts))
        k2 = np.where(np.logical_or.reduceat(bad, starts), -np.inf, k2)
        ok = (k1 <= k2) & (mid >= floor[active])
        lo[active] = np.where(ok, lo[active], mid)
        hi[active] = np.where(ok, mid, hi[active])
        klo[active] = np.where(ok, k1, klo[active])
        khi[active] = np.where(ok, k2, khi[active])


def monotone_gain(n: np.ndarray, nb: np.ndarray, tol_db: float, k_max: float,
                  start: int = 16) -> GainChoice:
    """The ``monotone`` criterion's minimum gain without building all F(F−1)/2 pairs.

    Solves :func:`~tiltgain.design.optimiser.minimum_gain` on a subset of the pair bounds
    (consecutive frequencies and a coarse grid of pairs at first), then checks the candidate
    against every pair with a running extreme: at gain K the worst pair ending at f_j is the
    one with the running minimum of |H| below it, so all F(F−1)/2 pairs are checked in O(F).
    Violated pairs are added and the subset solved again until none is violated. Each subset
    relaxes the full problem, so a candidate that meets every pair is the full problem's
    answer (for an infeasible row: the subset's minimax level is a lower bound of the full
    one, and the candidate attains it). Memory is O(F + pairs used).

    Parameters
    ----------
    n, nb : ndarray
        Complex ay/ayd parts ``H = n + K·nb`` on the increasing grid, shape (F,).
    tol_db, k_max : float

    Returns
    -------
    GainChoice
        As :func:`minimum_gain` on all pairs would give it.
    """
    F = n.size
    if F < 2:
        return GainChoice(0.0, True, 0.0, 0)
    level = 10.0 ** (tol_db / 20.0)
    pairs = {(i, i + 1) for i in range(F - 1)}
    step = max(F // start, 1)
    pairs |= {(i, j) for i in range(0, F, step) for j in range(i + step, F, step)}
    idx = np.arange(F)

    def worst_pairs(gain: float) -> tuple[np.ndarray, np.ndarray]:
        """Worst ratio of the pairs ending at each f_j (j >= 1), and its partner i."""
        mag = np.abs(n + gain * nb)
        run_min = np.minimum.accumulate(mag)
        arg = np.maximum.accumulate(np.where(mag == run_min, idx, 0))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(run_min[:-1] > 0, mag[1:] / run_min[:-1],
                             np.where(mag[1:] > 0, np.inf, 1.0))
        return ratio, arg[:-1]

    hi0 = float(np.max(worst_pairs(0.0)[0]))
    while True:
        i, j = (np.array(x, dtype=int) for x in zip(*sorted(pairs), strict=True))
        sub = _Cached(Bounds(n[j], nb[j], n[i], nb[i], j))
        c = level
        found = sub.smallest(level, k_max)
        feasible = found is not None
        gain = 0.0 if found is None else found
        if not feasible:
            if not np.isfinite(hi0):
                gain, c = 0.0, np.inf
            else:
                c = _bisect_level(sub, level, hi0, k_max)
                found = sub.smallest(c, k_max)
                gain = 0.0 if found is None else found
        ratio, partner = worst_pairs(gain)
        viol = np.flatnonzero(ratio > c * (1.0 + 1e-12))
        new = {(int(partner[k]), int(k + 1)) for k in viol} - pairs
        if not new:
            k = int(np.argmax(ratio))
            with np.errstate(divide="ignore"):
                rise = float(20.0 * np.log10(ratio[k]))
            return GainChoice(gain, feasible, rise, k + 1)
        pairs |= new


def _bisect_level(b: _Cached, lo: float, hi: float, k_max: float) -> float:
    """The scalar path's bisection on the level c (same steps as ``minimum_gain``)."""
    for _ in range(200):
        if hi <= lo * (1.0 + 1e-13):
            break
        mid = np.sqrt(lo * hi)
        if b.smallest(mid, k_max) is None:
            lo = mid
        else:
            hi = mid
    return float(hi)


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


BLOCK = 32
"""Vehicles per numpy pass in :func:`batch_sweep`: arrays of 32 × 12 speeds × 232 frequencies
stay in the cache; larger blocks measured slower on this machine (benchmarks/bench_batch.py)."""


def batch_sweep(config: Config, params: ParamSet | None = None,
                demand: tuple[np.ndarray, np.ndarray] | None = None,
                response: BatchResponse | None = None, with_dfz: bool = True,
                block: int = BLOCK, policy: str | None = None) -> BatchSweep:
    """The configured sweep for N vehicles at once.

    Parameters
    ----------
    config : Config
        Sweep settings (speeds, band, grid, criterion, tol, k_max) and, without ``params``,
        the vehicle.
    params : ParamSet, optional
        The vehicles; default: the config's vehicle alone.
    demand : (K_delta_d, K_theta_d), optional
        Fixed demand gains per speed [rad/(m/s²)] for every vehicle (see
        :func:`~tiltgain.linear.batch.batch_response`).
    response : BatchResponse, optional
        Precomputed responses on the criterion grid (skips the model; no blocks).
    with_dfz : bool
        Compute the load-transfer peaks (else they are 0).
    block : int
        Vehicles per numpy pass.
    policy : {"hold", "least-rise", "fail", "none"}, optional
        How rows that miss the criterion are decided; default the config's
        ``sweep.infeasible`` (the scalar :func:`~tiltgain.design.sweep.sweep`'s rows, status
        for status and gain for gain). :data:`POLICY_NONE` keeps the optimiser's least-rise
        gain with status ``infeasible``.

    Returns
    -------
    BatchSweep
    """
    s = config.sweep
    policy = policy or s.infeasible
    params = params or ParamSet.single(config.vehicle)
    freq = frequency_grid(s.band, s.points_per_decade)
    blocks: Any
    if response is not None:
        blocks = [response]
    else:
        blocks = (batch_response(params.take(np.arange(i, min(i + block, params.size)))
                                 if params.size > block else params,
                                 s.speeds_ms, freq, demand=demand, with_dfz=with_dfz)
                  for i in range(0, params.size, block))
    parts, pending = [], []
    offset = 0
    for r in blocks:
        part, later = _sweep_block(config, freq, r, policy)
        parts.append(part)
        if later is not None:
            pending.append((offset + later[0], *later[1:]))
        offset += r.ay_dtc.shape[0] * r.ay_dtc.shape[1]
    fields = {}
    for name in BatchSweep.__dataclass_fields__:
        if name in ("speeds", "freq_hz"):
            fields[name] = getattr(parts[0], name)
        elif len(parts) == 1:
            fields[name] = getattr(parts[0], name)
        else:
            fields[name] = np.concatenate([getattr(p, name) for p in parts], axis=0)
    if pending:
        # All infeasible rows of all blocks are bisected together (one loop, fewer passes).
        rows, n_a, n_b, ref, dfz_a, dfz_b = (np.concatenate(x) for x in zip(*pending,
                                                                          strict=True))
        g, _, rise, index = batch_minimum_gain(n_a, n_b, ref, s.tol, s.k_max)
        S = len(s.speeds_ms)
        flat = {k: fields[k].reshape(-1) for k in
                ("K_dtheta", "criterion_excess_db", "rise_index", "dfz_peak")}
        flat["K_dtheta"][rows] = g
        flat["criterion_excess_db"][rows] = np.round(np.where(np.isfinite(rise), rise, 0.0),
                                                     6) + 0.0
        flat["rise_index"][rows] = index
        if dfz_a.shape[1]:
            flat["dfz_peak"][rows] = np.nan_to_num(np.max(np.abs(dfz_a + g[:, None] * dfz_b),
                                                          axis=1))
        for k, v in flat.items():
            fields[k] = v.reshape(-1, S)
    if policy == "least-rise":
        fields["status"] = np.where(fields["status"] == 1, 4, fields["status"])
    return BatchSweep(**fields)


def _monotone_worst(n: np.ndarray, nb: np.ndarray, gain: float) -> tuple[float, int]:
    """:func:`~tiltgain.design.optimiser.worst_rise` of all ``monotone`` pair bounds at
    ``gain`` in O(F): the worst pair ending at f_j is with the smallest |H| below it.
    Returns the worst ratio [dB] and the index j of its higher frequency."""
    mag = np.abs(n + gain * nb)
    if mag.size < 2:
        return 0.0, 0
    run_min = np.minimum.accumulate(mag)[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(run_min > 0, mag[1:] / run_min, np.where(mag[1:] > 0, np.inf, 1.0))
    k = int(np.argmax(ratio))
    with np.errstate(divide="ignore"):
        return float(20.0 * np.log10(ratio[k])), k + 1


def hold_anchors(ok: np.ndarray, speeds: np.ndarray) -> np.ndarray:
    """For every (vehicle, speed), the index of the nearest ok speed of that vehicle.

    As :func:`tiltgain.design.sweep.apply_policy`: nearest in speed, on a tie the higher
    speed; −1 where the vehicle has no ok speed.

    Parameters
    ----------
    ok : ndarray of bool
        Shape (N, S).
    speeds : ndarray
        [m/s], shape (S,).
    """
    N, S = ok.shape
    best = np.full((N, S), -1, dtype=int)
    dist = np.full((N, S), np.inf)
    for k in np.argsort(-speeds, kind="stable"):  # higher speeds first: they win ties
        d = np.abs(speeds - speeds[k])[None, :]
        take = ok[:, k][:, None] & (d < dist)
        best = np.where(take, k, best)
        dist = np.where(take, d, dist)
    return best


def _sweep_block(config: Config, freq: np.ndarray, r: BatchResponse, policy: str):
    """One block: feasible rows solved, rows held (policy ``hold``), the other infeasible
    rows handed back for the common bisection.

    Returns the block's BatchSweep and ``(rows, n_a, n_b, ref, dfz_a, dfz_b)`` of the rows
    still to bisect (row = vehicle·S + speed within the block), or None.
    """
    s = config.sweep
    N, S, F = r.ay_dtc.shape
    n_a = r.ay_dtc.reshape(N * S, F)
    n_b = r.ay_per_gain.reshape(N * S, F)
    steady = r.ay_steady.reshape(-1)
    stable = r.stable.reshape(-1)
    gain = np.zeros(N * S)
    feasible = np.zeros(N * S, dtype=bool)
    rise = np.zeros(N * S)
    index = np.zeros(N * S, dtype=int)
    rows = np.flatnonzero(stable)
    later = None
    if s.criterion in ("no-rise", "below-demand"):
        ref = np.abs(steady[rows]) if s.criterion == "no-rise" else np.ones(rows.size)
        sub = slice(None) if rows.size == N * S else rows
        a, b = n_a[sub], n_b[sub]
        level = 10.0 ** (s.tol / 20.0)
        alpha, beta, na2 = _coefficients(a, b)
        g, f = _interval_solve(alpha, beta, na2, ref ** 2, np.full(rows.size, level), s.k_max)
        ratio = _ratio(a, b, ref, np.where(f, g, 0.0))
        ix = np.argmax(ratio, axis=1)
        with np.errstate(divide="ignore"):
            ri = 20.0 * np.log10(ratio[np.arange(rows.size), ix])
        gain[rows], feasible[rows], rise[rows], index[rows] = np.where(f, g, 0.0), f, ri, ix
        bad = np.flatnonzero(~f)
        if bad.size:
            empty = np.zeros((bad.size, 0), dtype=complex)
            da = (r.dfz_dtc.reshape(N * S, F)[rows[bad]] if r.dfz_dtc is not None else empty)
            db = (r.dfz_per_gain.reshape(N * S, F)[rows[bad]] if r.dfz_per_gain is not None
                  else empty)
            later = (rows[bad], a[bad], b[bad], ref[bad], da, db)
    elif s.criterion == "monotone":
        for k in rows:
            ch = monotone_gain(n_a[k], n_b[k], s.tol, s.k_max)
            gain[k], feasible[k], rise[k], index[k] = (ch.gain, ch.feasible, ch.rise_db,
                                                       ch.rise_index)
    else:  # pragma: no cover - validated by the vehicle file
        raise ValueError(f"unknown criterion {s.criterion!r}")
    status = np.where(stable, np.where(feasible & (steady > 0), 0, 1), 2)
    if policy == "hold" and np.any(status == 1):
        anchor = hold_anchors((status == 0).reshape(N, S), np.asarray(r.speeds))
        anchor = (anchor + (np.arange(N) * S)[:, None]).reshape(-1)
        held = np.flatnonzero((status == 1) & (anchor >= np.repeat(np.arange(N) * S, S)))
        gain[held] = gain[anchor[held]]
        status[held] = 3
        if s.criterion == "monotone":
            for k in held:
                rise[k], index[k] = _monotone_worst(n_a[k], n_b[k], float(gain[k]))
        else:
            ref_h = np.abs(steady[held]) if s.criterion == "no-rise" else np.ones(held.size)
            ratio = _ratio(n_a[held], n_b[held], ref_h, gain[held])
            ix = np.argmax(ratio, axis=1)
            with np.errstate(divide="ignore"):
                rise[held] = 20.0 * np.log10(ratio[np.arange(held.size), ix])
            index[held] = ix
        if later is not None:
            keep = status[later[0]] == 1
            later = tuple(x[keep] for x in later) if np.any(keep) else None
    rise = np.where(np.isfinite(rise), rise, 0.0)
    if r.dfz_dtc is not None and r.dfz_per_gain is not None:
        gk = gain.reshape(N, S)[..., None]
        dfz0 = (r.dtc_dfz_peak if r.dtc_dfz_peak is not None
                else np.max(np.abs(r.dfz_dtc), axis=2))
        dfz = np.max(np.abs(r.dfz_dtc + gk * r.dfz_per_gain), axis=2)
    else:
        dfz0 = dfz = np.zeros((N, S))
    st = r.stable
    return BatchSweep(speeds=r.speeds, freq_hz=freq, K_dtheta=gain.reshape(N, S),
                      status=status.reshape(N, S),
                      criterion_excess_db=np.round(rise.reshape(N, S), 6) + 0.0,
                      rise_index=index.reshape(N, S),
                      K_delta_d=np.where(st, r.K_delta_d, 0.0),
                      K_theta_d=np.where(st, r.K_theta_d, 0.0),
                      ay_steady=np.where(st, r.ay_steady, 0.0),
                      dfz_peak_dtc=np.where(st, np.nan_to_num(dfz0), 0.0),
                      dfz_peak=np.where(st, np.nan_to_num(dfz), 0.0)), later
