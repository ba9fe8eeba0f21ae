"""Rows of the criterion and the optimiser's answer for each: the steps every sweep shares.

A row is one (vehicle, speed): the closed-loop ay/ayd ``H = a + K·b`` on the criterion grid.
:func:`optimise_rows` finds every row's minimum gain exactly without the least-rise search;
:func:`search_least_rise` and :func:`search_reference` find the least-rise gain of the rows that
need it (``monotone`` row by row, the reference criteria all rows of all blocks in one
bisection); :func:`held_rise` measures rows at given gains. :func:`closed_loops` gives a
schedule's closed loop and the paper's DTC from one open loop. Statuses are indices into
:data:`tiltgain.design.schedule.STATUSES`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..config import Config
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray, ComplexArray
from ..linear.response import ClosedLoop, OpenLoop
from .coupled_bounds import coupled_binding, coupled_intervals
from .intervals import batch_minimum_gain, binding_bounds, interval_range, level_free, ratio
from .monotone import monotone_gain, monotone_worst
from .optimiser import Bounds, IntArray, minimum_gain, smallest_admissible_gain
from .schedule import DTC_LAW, STATUS_CODES, STATUSES

__all__ = ["OK", "HELD", "LEAST_RISE", "INFEASIBLE", "UNSTABLE", "Rows", "Decided",
           "optimise_rows", "feasible_rows", "binding_rows", "held_rise", "search_least_rise",
           "search_reference", "closed_loops"]

OK, HELD, LEAST_RISE, INFEASIBLE = (STATUS_CODES[s] for s in
                                    ("ok", "held", "least-rise", "infeasible"))
UNSTABLE = STATUSES.index("unstable")


@dataclass(frozen=True)
class Rows:
    """The criterion's response of R = N·S rows: ``H = a + K·b`` on the grid.

    Attributes
    ----------
    a, b : ndarray
        Complex, shape (R, F).
    steady : ndarray
        H at s = 0, shape (R,).
    stable : ndarray of bool
        Shape (R,).
    shape : tuple of int
        (N, S).
    """

    a: ComplexArray
    b: ComplexArray
    steady: FloatArray
    stable: BoolArray
    shape: tuple[int, int]
    c: ComplexArray | None = None
    steady_varies: BoolArray | None = None
    steady_parts: tuple[FloatArray, FloatArray] | None = None

    @classmethod
    def of(cls, cl: ClosedLoop, stable: BoolArray) -> Rows:
        shape = np.broadcast_shapes(cl.ay_dtc.shape, cl.ay_per_gain.shape)
        N, S, F = (1, 1, shape[0]) if len(shape) == 1 else shape   # one row, or (N, S, F)
        c = varies = None
        parts: tuple[FloatArray, FloatArray] = (np.zeros(0), np.zeros(0))
        if cl.den_per_gain is not None:
            c = np.broadcast_to(cl.den_per_gain, (N, S, F)).reshape(N * S, F)
            s0 = np.broadcast_to(cl.ay_steady, (N, S))
            s1 = np.broadcast_to(np.asarray(cl.ay_steady_per_gain), (N, S))
            s2 = np.broadcast_to(np.asarray(cl.steady_den_per_gain), (N, S))
            # steady state (s0 + K·s1)/(1 + K·s2) is the same at every K iff s1 = s0·s2
            varies = ~np.isclose(s1, s0 * s2, rtol=1e-9, atol=1e-12 * np.abs(s0))
            varies = varies.reshape(-1)
            parts = (np.array(s1, dtype=float).reshape(-1), np.array(s2, dtype=float).reshape(-1))
        return cls(cl.ay_dtc.reshape(N * S, F), cl.ay_per_gain.reshape(N * S, F),
                   cl.ay_steady.reshape(-1), np.broadcast_to(stable, (N, S)).reshape(-1),
                   (N, S), c, varies, None if c is None else parts)

    def steady_at(self, gains: FloatArray) -> FloatArray:
        """H at s = 0 of every row at its gain (``steady`` unless it moves with K)."""
        if self.steady_parts is None or self.steady_varies is None:
            return self.steady
        s1, s2 = self.steady_parts
        with np.errstate(all="ignore"):
            moved = (self.steady + gains * s1) / (1.0 + gains * s2)
        return np.asarray(np.where(self.steady_varies, moved, self.steady))

    def fraction(self, rows: IntArray | int | np.intp) -> ComplexArray | None:
        """The denominator's part ``e`` of ``H = (a + K·b)/(1 + K·e)`` of the rows (``coupled``),
        or None where H is affine in K."""
        return None if self.c is None else self.c[rows]

    def reference(self, criterion: str, rows: npt.ArrayLike) -> FloatArray:
        """The bound's reference |H| may not exceed, for reference criteria."""
        rows = np.asarray(rows)
        return (np.abs(self.steady[rows]) if criterion == "no-rise"
                else np.ones(rows.size))

    def bounds(self, criterion: str, k: int) -> Bounds:
        """Row ``k``'s bounds under the ``coupled`` servo, where ay/ayd = (a + K·b)/(1 + K·c):
        ``|a + K·b| <= level·ref·|1 + K·c|`` at each frequency, one quadratic inequality in K
        each (:mod:`.optimiser`)."""
        assert self.c is not None
        n = self.a.shape[1]
        if (criterion == "no-rise" and self.steady_varies is not None
                and self.steady_varies[k] and self.steady_parts is not None):
            # the steady state (s0 + K·s1)/(1 + K·s2) moves with K: |a + K·b|·|1 + K·s2| <=
            # level·|s0 + K·s1|·|1 + K·c|, quartic in K (fixed demand gains, kinematic law)
            s1, s2 = (float(x[k]) for x in self.steady_parts)
            return Bounds(self.a[k], self.b[k], np.full(n, self.steady[k], dtype=complex),
                          np.full(n, s1, dtype=complex), np.arange(n),
                          e_b=np.full(n, s2, dtype=complex), f_b=self.c[k])
        ref = float(self.reference(criterion, [k])[0])
        return Bounds(self.a[k], self.b[k], np.full(n, ref, dtype=complex), ref * self.c[k],
                      np.arange(n))

    def ratios(self, criterion: str, rows: IntArray, gains: FloatArray) -> FloatArray:
        """|H(K)|/ref of the rows at their gains, shape (rows, F) (reference criteria): under
        the ``coupled`` servo :meth:`Bounds.ratio` of each row's :meth:`bounds`, all rows at
        once (the same arithmetic element for element)."""
        if self.c is None:
            return ratio(self.a[rows], self.b[rows], self.reference(criterion, rows), gains)
        g = np.asarray(gains, dtype=float)[:, None]
        a, b, c = self.a[rows], self.b[rows], self.c[rows]
        ref = self.reference(criterion, rows).astype(complex)[:, None]
        num = np.abs(a + g * b)
        den = np.abs(ref + g * (ref * c))
        if (criterion == "no-rise" and self.steady_varies is not None
                and self.steady_parts is not None):
            m = np.flatnonzero(self.steady_varies[rows])
            if m.size:     # the steady state moves with K: the quartic form of bounds()
                gm = g[m]
                s0 = self.steady[rows[m]].astype(complex)[:, None]
                s1, s2 = (x[rows[m]].astype(complex)[:, None] for x in self.steady_parts)
                num[m] = np.abs(a[m] + gm * b[m]) * np.abs(1.0 + gm * s2)
                den[m] = np.abs(s0 + gm * s1) * np.abs(1.0 + gm * c[m])
        with np.errstate(divide="ignore", invalid="ignore"):
            out = num / den
        return np.asarray(np.where(den > 0, out, np.where(num > 0, np.inf, 1.0)))

    def worst(self, criterion: str, rows: IntArray, gains: FloatArray,
              ) -> tuple[FloatArray, IntArray]:
        """The worst ratio [dB] of the rows at their gains and its grid index (reference
        criteria; :func:`~.optimiser.worst_rise` of each row)."""
        r = self.ratios(criterion, rows, gains)
        index = np.argmax(r, axis=1) if r.shape[1] else np.zeros(rows.size, dtype=np.intp)
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(r[np.arange(rows.size), index]), index


@dataclass
class Decided:
    """The optimiser's answer and the policy's decision for R rows (flat arrays).

    ``gain``, ``status``, ``rise_db`` and ``rise_index`` are what the table holds; ``feasible``,
    ``opt_gain``, ``opt_rise_db`` and ``opt_index`` the optimiser's own answer (its least-rise
    gain where not feasible, if it was searched: ``searched``).
    """

    gain: FloatArray
    status: IntArray
    rise_db: FloatArray
    rise_index: IntArray
    feasible: BoolArray
    opt_gain: FloatArray
    opt_rise_db: FloatArray
    opt_index: IntArray
    searched: BoolArray = field(default_factory=lambda: np.zeros(0, dtype=bool))


def optimise_rows(config: Config, rows: Rows) -> Decided:
    """Step 1: each stable row's minimum gain, without the least-rise search.

    Rows with no admissible gain answer gain 0 (their worst ratio there), not feasible.
    """
    s = config.sweep
    R = rows.steady.size
    gain, rise = np.zeros(R), np.zeros(R)
    feasible = np.zeros(R, dtype=bool)
    index = np.zeros(R, dtype=np.intp)
    idx = np.flatnonzero(rows.stable)
    level = 10.0 ** (s.tol / 20.0)
    if s.criterion == "monotone":
        for k in idx:
            m = monotone_gain(rows.a[k], rows.b[k], s.tol, s.k_max, least_rise=False,
                              e=rows.fraction(k))
            gain[k], feasible[k], rise[k], index[k] = m.gain, m.feasible, m.rise_db, m.rise_index
    elif rows.c is not None:
        lo, hi, single = coupled_intervals(rows, idx, s.criterion, level, s.k_max)
        f = (lo <= hi) & ~single
        chosen = np.where(f, lo, 0.0)
        for j in np.flatnonzero(single):
            found = smallest_admissible_gain(rows.bounds(s.criterion, int(idx[j])), level,
                                             s.k_max)
            chosen[j], f[j] = (0.0, False) if found is None else (found, True)
        gain[idx], feasible[idx] = chosen, f
        rise[idx], index[idx] = rows.worst(s.criterion, idx, chosen)
    elif s.criterion in ("no-rise", "below-demand"):
        lo, hi = _admissible(config, rows, idx)
        f = lo <= hi
        g = np.where(f, lo, 0.0)
        gain[idx], feasible[idx] = g, f
        rise[idx], index[idx] = rows.worst(s.criterion, idx, g)
    else:  # pragma: no cover - validated by the vehicle file
        raise ValueError(f"unknown criterion {s.criterion!r}")
    status = np.where(rows.stable, np.where(feasible & (rows.steady_at(gain) > 0), OK,
                                            INFEASIBLE), UNSTABLE)
    return Decided(gain=gain, status=status, rise_db=rise, rise_index=index, feasible=feasible,
                   opt_gain=gain.copy(), opt_rise_db=rise.copy(), opt_index=index.copy(),
                   searched=np.zeros(R, dtype=bool))


def feasible_rows(config: Config, rows: Rows) -> BoolArray:
    """Which rows would be ``ok`` (stable, a steady state of the demand's sign and some gain
    in 0..k_max that meets the criterion), without their gains: :func:`optimise_rows`'s status
    test alone, what the boundary search repeats."""
    return binding_rows(config, rows)[0]


def binding_rows(config: Config, rows: Rows) -> tuple[BoolArray, IntArray]:
    """:func:`feasible_rows` and, for a reference criterion, the columns of the bounds that
    decide each row (:func:`~.intervals.binding_bounds`; -1 where the row is not tested or
    the criterion is ``monotone``), shape (R, 3)."""
    s = config.sweep
    out = np.zeros(rows.steady.size, dtype=bool)
    binding = np.full((rows.steady.size, 3), -1, dtype=np.intp)
    idx = np.flatnonzero(rows.stable & (rows.steady > 0))
    if s.criterion == "monotone":
        for k in idx:
            out[k] = monotone_gain(rows.a[k], rows.b[k], s.tol, s.k_max, least_rise=False,
                                   e=rows.fraction(k)).feasible
    elif rows.c is not None:
        level = 10.0 ** (s.tol / 20.0)
        lo, hi, single, binding[idx] = coupled_binding(rows, idx, s.criterion, level, s.k_max)
        out[idx] = lo <= hi
        for k in idx[single]:
            out[k] = smallest_admissible_gain(rows.bounds(s.criterion, int(k)), level,
                                              s.k_max) is not None
    elif s.criterion in ("no-rise", "below-demand"):
        ref = rows.reference(s.criterion, idx)
        alpha, beta, na2 = level_free(rows.a[idx], rows.b[idx])
        lo, hi, binding[idx] = binding_bounds(alpha, beta, na2, ref ** 2,
                                              np.full(idx.size, 10.0 ** (s.tol / 20.0)),
                                              s.k_max)
        out[idx] = lo <= hi
    return out, binding


def _admissible(config: Config, rows: Rows, idx: IntArray) -> tuple[FloatArray, FloatArray]:
    """The admissible [lo, hi] of the rows ``idx`` at the level tol (a reference criterion,
    H affine in K)."""
    s = config.sweep
    ref = rows.reference(s.criterion, idx)
    sub = slice(None) if idx.size == rows.steady.size else idx
    alpha, beta, na2 = level_free(rows.a[sub], rows.b[sub])
    return interval_range(alpha, beta, na2, ref ** 2,
                          np.full(idx.size, 10.0 ** (s.tol / 20.0)), s.k_max)


def held_rise(config: Config, rows: Rows, d: Decided, held: IntArray,
              gains: FloatArray) -> None:
    """Give the rows ``held`` the table gains ``gains`` (status held) and measure the worst
    ratio of the criterion there (in place)."""
    s = config.sweep
    d.gain[held] = gains
    d.status[held] = HELD
    if s.criterion == "monotone":
        d.rise_db[held], d.rise_index[held] = monotone_worst(rows.a[held], rows.b[held],
                                                             d.gain[held], rows.fraction(held))
    else:
        d.rise_db[held], d.rise_index[held] = rows.worst(s.criterion, held, d.gain[held])


def search_least_rise(config: Config, rows: Rows, d: Decided, need: BoolArray) -> None:
    """Step 3 for one block: the least-rise gain of the rows in ``need`` (monotone only; the
    reference criteria are searched across blocks by :func:`search_reference`)."""
    s = config.sweep
    for k in np.flatnonzero(need):
        m = monotone_gain(rows.a[k], rows.b[k], s.tol, s.k_max, e=rows.fraction(k))
        d.opt_gain[k], d.opt_rise_db[k], d.opt_index[k] = m.gain, m.rise_db, m.rise_index
        d.searched[k] = True
        if d.status[k] != HELD:
            d.gain[k], d.rise_db[k], d.rise_index[k] = m.gain, m.rise_db, m.rise_index


def search_reference(config: Config, pending: list[tuple[Rows, Decided, IntArray]]) -> None:
    """Step 3 for reference criteria: every pending row of every block in one bisection."""
    s = config.sweep
    for r, d, k in pending:
        if r.c is not None:                 # coupled: row by row, the same exact bisection
            for j in k:
                m = minimum_gain(r.bounds(s.criterion, int(j)), s.tol, s.k_max)
                d.opt_gain[j], d.opt_rise_db[j], d.opt_index[j] = m.gain, m.rise_db, m.rise_index
                d.searched[j] = True
                if d.status[j] != HELD:
                    d.gain[j], d.rise_db[j], d.rise_index[j] = m.gain, m.rise_db, m.rise_index
    pending = [p for p in pending if p[0].c is None]
    parts = [(r.a[k], r.b[k], r.reference(s.criterion, k)) for r, _, k in pending if k.size]
    if not parts:
        return
    a, b, ref = (np.concatenate(x) for x in zip(*parts, strict=True))
    g, _, rise, index = batch_minimum_gain(a, b, ref, s.tol, s.k_max)
    start = 0
    for _, d, k in pending:
        sl = slice(start, start + k.size)
        start += k.size
        d.opt_gain[k], d.opt_rise_db[k], d.opt_index[k] = g[sl], rise[sl], index[sl]
        d.searched[k] = True
        table = k[d.status[k] != HELD]
        keep = d.status[k] != HELD
        d.gain[table], d.rise_db[table], d.rise_index[table] = (g[sl][keep], rise[sl][keep],
                                                                index[sl][keep])


def closed_loops(config: Config, ol: OpenLoop, params: ParamSet,
                 fixed: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
                 with_dfz: bool = True) -> tuple[ClosedLoop, ClosedLoop]:
    """The schedule's closed loop (its law, or ``fixed`` demand gains per speed) and the paper's
    DTC (kinematic law, each vehicle's own Kθd, read at Kδθ = 0) from one open loop."""
    speeds = ol.speeds
    N, S = params.size, speeds.size
    law = params.base.controller.steer_demand
    with np.errstate(all="ignore"):
        if fixed is None:
            cl = ol.law_loop(params, law, with_dfz)
        else:
            kdd = np.broadcast_to(np.asarray(fixed[0], dtype=float)[None, :], (N, S)).copy()
            ktd = np.broadcast_to(np.asarray(fixed[1], dtype=float)[None, :], (N, S)).copy()
            cl = ol.closed_loop(kdd, ktd, with_dfz)
        if fixed is None and law == DTC_LAW and cl.den_per_gain is None:
            return cl, cl
        return cl, ol.law_loop(params, DTC_LAW, with_dfz, with_gain=False)
