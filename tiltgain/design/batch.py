"""The gain sweep of N vehicles at S speeds in numpy passes: optimiser, policy, row figures.

One core for every sweep of the package (:func:`tiltgain.design.sweep.sweep` is N = 1, a
study chunk or a sensitivity batch is N vehicles): the closed loop of every (vehicle, speed)
row comes from one evaluation of the linear model (:mod:`tiltgain.linear.response`), then

1. each row's minimum gain is found exactly (:mod:`.intervals` for ``no-rise`` and
   ``below-demand``, :mod:`.monotone` for ``monotone``) — without the least-rise search;
2. the ``sweep.infeasible`` policy decides the rows that miss the criterion (:func:`decide`):
   ``hold`` gives them the gain of the nearest speed that meets it (status ``held``),
   ``least-rise`` the gain of least worst excess, ``fail`` leaves them ``infeasible``;
3. only the rows whose gain is the least-rise gain are bisected on the level (all rows of all
   blocks in one loop): under ``hold`` no work is spent on a gain that is thrown away.

Statuses are indices into :data:`tiltgain.design.schedule.STATUSES`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..config import Config
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray, ComplexArray
from ..linear.response import ClosedLoop, OpenLoop, demand, open_loop
from ..linear.vehicle_system import model_blocks
from .intervals import batch_minimum_gain, interval_range, level_free, ratio
from .monotone import monotone_gain, monotone_worst
from .optimiser import IntArray
from .schedule import DTC_LAW, STATUS_CODES, STATUSES, frequency_grid

__all__ = ["BatchSweep", "POLICY_NONE", "BLOCK", "Rows", "Decided", "hold_anchors",
           "optimise_rows", "decide", "search_least_rise", "search_reference", "batch_sweep",
           "closed_loops"]

OK, HELD, LEAST_RISE, INFEASIBLE = (STATUS_CODES[s] for s in
                                    ("ok", "held", "least-rise", "infeasible"))
UNSTABLE = STATUSES.index("unstable")

POLICY_NONE = "none"
"""``policy`` that leaves the optimiser's rows undecided: status ``infeasible`` with the
least-rise gain (what the optimiser alone answers)."""

BLOCK = 32
"""Vehicles per numpy pass in :func:`batch_sweep`: arrays of 32 × 12 speeds × 232 frequencies
stay in the cache; larger blocks measured slower on this machine (benchmarks/bench_batch.py)."""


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
        Index into :data:`~tiltgain.design.schedule.STATUSES`, shape (N, S).
    criterion_excess_db : ndarray
        Worst ratio of the criterion at the chosen gain [dB], shape (N, S).
    rise_index : ndarray of int
        Grid index where it occurs, shape (N, S).
    K_delta_d, K_theta_d, ay_steady : ndarray
        Shape (N, S), as in :class:`~tiltgain.design.schedule.ScheduleRow` (0 where unstable).
    dfz_peak_dtc, dfz_peak : ndarray
        Peak |ΔFz/ayd| over the grid of the paper's DTC (kinematic law, Kδθ = 0) and at the
        chosen gain [N/(m/s²)], shape (N, S); NaN-free (0 where unstable).
    """

    speeds: FloatArray
    freq_hz: FloatArray
    K_dtheta: FloatArray
    status: IntArray
    criterion_excess_db: FloatArray
    rise_index: IntArray
    K_delta_d: FloatArray
    K_theta_d: FloatArray
    ay_steady: FloatArray
    dfz_peak_dtc: FloatArray
    dfz_peak: FloatArray

    def status_text(self) -> npt.NDArray[np.object_]:
        """Status as strings, shape (N, S)."""
        return np.asarray(STATUSES, dtype=object)[self.status]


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
    speeds : ndarray
        [m/s], shape (S,).
    """

    a: ComplexArray
    b: ComplexArray
    steady: FloatArray
    stable: BoolArray
    shape: tuple[int, int]
    speeds: FloatArray

    @classmethod
    def of(cls, cl: ClosedLoop, stable: BoolArray, speeds: FloatArray) -> Rows:
        N, S, F = np.broadcast_shapes(cl.ay_dtc.shape, cl.ay_per_gain.shape)
        return cls(cl.ay_dtc.reshape(N * S, F), cl.ay_per_gain.reshape(N * S, F),
                   cl.ay_steady.reshape(-1), np.broadcast_to(stable, (N, S)).reshape(-1),
                   (N, S), speeds)

    def reference(self, criterion: str, rows: npt.ArrayLike) -> FloatArray:
        """The bound's reference |H| may not exceed, for reference criteria."""
        rows = np.asarray(rows)
        return (np.abs(self.steady[rows]) if criterion == "no-rise"
                else np.ones(rows.size))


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
    if s.criterion in ("no-rise", "below-demand"):
        ref = rows.reference(s.criterion, idx)
        sub = slice(None) if idx.size == R else idx
        a, b = rows.a[sub], rows.b[sub]
        alpha, beta, na2 = level_free(a, b)
        lo, hi = interval_range(alpha, beta, na2, ref ** 2,
                                np.full(idx.size, 10.0 ** (s.tol / 20.0)), s.k_max)
        f = lo <= hi
        g = np.where(f, lo, 0.0)
        worst = ratio(a, b, ref, g)
        ix = np.argmax(worst, axis=1)
        with np.errstate(divide="ignore"):
            ri = 20.0 * np.log10(worst[np.arange(idx.size), ix])
        gain[idx], feasible[idx], rise[idx], index[idx] = g, f, ri, ix
    elif s.criterion == "monotone":
        for k in idx:
            m = monotone_gain(rows.a[k], rows.b[k], s.tol, s.k_max, least_rise=False)
            gain[k], feasible[k], rise[k], index[k] = m.gain, m.feasible, m.rise_db, m.rise_index
    else:  # pragma: no cover - validated by the vehicle file
        raise ValueError(f"unknown criterion {s.criterion!r}")
    status = np.where(rows.stable, np.where(feasible & (rows.steady > 0), OK, INFEASIBLE),
                      UNSTABLE)
    return Decided(gain=gain, status=status, rise_db=rise, rise_index=index, feasible=feasible,
                   opt_gain=gain.copy(), opt_rise_db=rise.copy(), opt_index=index.copy(),
                   searched=np.zeros(R, dtype=bool))


def hold_anchors(ok: BoolArray, speeds: FloatArray) -> IntArray:
    """For every (vehicle, speed), the index of the nearest ok speed of that vehicle.

    Nearest in speed, on a tie the higher speed (the smaller gain); −1 where the vehicle has
    no ok speed.

    Parameters
    ----------
    ok : ndarray of bool
        Shape (N, S).
    speeds : ndarray
        [m/s], shape (S,).
    """
    N, S = ok.shape
    best = np.full((N, S), -1, dtype=np.intp)
    dist = np.full((N, S), np.inf)
    for k in np.argsort(-speeds, kind="stable"):  # higher speeds first: they win ties
        d = np.abs(speeds - speeds[k])[None, :]
        take = ok[:, k][:, None] & (d < dist)
        best = np.where(take, k, best)
        dist = np.where(take, d, dist)
    return best


def decide(config: Config, rows: Rows, d: Decided, policy: str) -> BoolArray:
    """Step 2: the policy's status and gain of every row that misses the criterion.

    Updates ``d`` in place (held rows get their anchor's gain and the worst ratio there) and
    returns the rows whose table gain is the least-rise gain (to be searched, step 3).
    """
    s = config.sweep
    N, S = rows.shape
    bad = d.status == INFEASIBLE
    if policy == "hold" and np.any(bad):
        anchor = hold_anchors((d.status == OK).reshape(N, S), rows.speeds)
        has = (anchor >= 0).reshape(-1)
        anchor = (anchor + (np.arange(N) * S)[:, None]).reshape(-1)
        held = np.flatnonzero(bad & has)
        d.gain[held] = d.gain[anchor[held]]
        d.status[held] = HELD
        if s.criterion == "monotone":
            d.rise_db[held], d.rise_index[held] = monotone_worst(rows.a[held], rows.b[held],
                                                                 d.gain[held])
        else:
            worst = ratio(rows.a[held], rows.b[held], rows.reference(s.criterion, held),
                          d.gain[held])
            ix = np.argmax(worst, axis=1)
            with np.errstate(divide="ignore"):
                d.rise_db[held] = 20.0 * np.log10(worst[np.arange(held.size), ix])
            d.rise_index[held] = ix
    elif policy == "least-rise":
        d.status[bad] = LEAST_RISE
    # The least-rise gain is the table's gain where the row stays undecided or is least-rise.
    return np.asarray((d.status == INFEASIBLE) | (d.status == LEAST_RISE)) & ~d.feasible


def search_least_rise(config: Config, rows: Rows, d: Decided, need: BoolArray) -> None:
    """Step 3 for one block: the least-rise gain of the rows in ``need`` (monotone only; the
    reference criteria are searched across blocks by :func:`search_reference`)."""
    s = config.sweep
    for k in np.flatnonzero(need):
        m = monotone_gain(rows.a[k], rows.b[k], s.tol, s.k_max)
        d.opt_gain[k], d.opt_rise_db[k], d.opt_index[k] = m.gain, m.rise_db, m.rise_index
        d.searched[k] = True
        if d.status[k] != HELD:
            d.gain[k], d.rise_db[k], d.rise_index[k] = m.gain, m.rise_db, m.rise_index


def search_reference(config: Config, pending: list[tuple[Rows, Decided, IntArray]]) -> None:
    """Step 3 for reference criteria: every pending row of every block in one bisection."""
    s = config.sweep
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
            kdd, ktd = demand(params, speeds, law, ol.lateral_dc)
        else:
            kdd = np.broadcast_to(np.asarray(fixed[0], dtype=float)[None, :], (N, S)).copy()
            ktd = np.broadcast_to(np.asarray(fixed[1], dtype=float)[None, :], (N, S)).copy()
        cl = ol.closed_loop(kdd, ktd, with_dfz)
        if fixed is None and law == DTC_LAW:
            return cl, cl
        return cl, ol.closed_loop(*demand(params, speeds, DTC_LAW, ol.lateral_dc), with_dfz,
                                  with_gain=False)


def batch_sweep(config: Config, params: ParamSet | None = None,
                demand_gains: tuple[npt.ArrayLike, npt.ArrayLike] | None = None,
                with_dfz: bool = True, block: int = BLOCK,
                policy: str | None = None) -> BatchSweep:
    """The configured sweep for N vehicles at once.

    Parameters
    ----------
    config : Config
        Sweep settings (speeds, band, grid, criterion, tol, k_max) and, without ``params``,
        the vehicle.
    params : ParamSet, optional
        The vehicles; default: the config's vehicle alone.
    demand_gains : (K_delta_d, K_theta_d), optional
        Fixed demand gains per speed [rad/(m/s²)] for every vehicle (a robust schedule's).
    with_dfz : bool
        Compute the load-transfer peaks (else they are 0).
    block : int
        Vehicles per numpy pass.
    policy : {"hold", "least-rise", "fail", "none"}, optional
        How rows that miss the criterion are decided; default the config's
        ``sweep.infeasible`` (:func:`tiltgain.design.sweep.sweep`'s rows, status for status
        and gain for gain). :data:`POLICY_NONE` keeps the least-rise gain, status infeasible.

    Returns
    -------
    BatchSweep
    """
    s = config.sweep
    policy = policy or s.infeasible
    params = params or ParamSet.single(config.vehicle)
    freq = frequency_grid(s.band, s.points_per_decade)
    speeds = np.asarray(s.speeds_ms, dtype=float)
    parts, pending = [], []
    for i in range(0, params.size, block):
        p = params.take(np.arange(i, min(i + block, params.size))) if params.size > block \
            else params
        ol = open_loop(model_blocks(p, speeds), freq, with_dfz)
        cl, dtc = closed_loops(config, ol, p, demand_gains, with_dfz)
        rows = Rows.of(cl, ol.stable, speeds)
        d = optimise_rows(config, rows)
        need = decide(config, rows, d, policy)
        if s.criterion == "monotone":
            search_least_rise(config, rows, d, need)
        else:
            pending.append((rows, d, np.flatnonzero(need)))
        parts.append((rows, d, cl, dtc, ol.stable))
    search_reference(config, pending)
    out = [_block_result(rows, d, cl, dtc, stable) for rows, d, cl, dtc, stable in parts]
    fields = {name: np.concatenate([getattr(o, name) for o in out], axis=0)
              for name in BatchSweep.__dataclass_fields__ if name not in ("speeds", "freq_hz")}
    return BatchSweep(speeds=speeds, freq_hz=freq, **fields)


def _block_result(rows: Rows, d: Decided, cl: ClosedLoop, dtc: ClosedLoop, stable: BoolArray,
                  ) -> BatchSweep:
    N, S = rows.shape
    rise = np.where(np.isfinite(d.rise_db), d.rise_db, 0.0)
    st = np.broadcast_to(stable, (N, S))
    if cl.dfz_dtc is not None and cl.dfz_per_gain is not None and dtc.dfz_dtc is not None:
        gk = d.gain.reshape(N, S)[..., None]
        dfz0 = np.max(np.abs(dtc.dfz_dtc), axis=2)
        dfz = np.max(np.abs(cl.dfz_dtc + gk * cl.dfz_per_gain), axis=2)
    else:
        dfz0 = dfz = np.zeros((N, S))
    return BatchSweep(speeds=rows.speeds, freq_hz=np.zeros(0), K_dtheta=d.gain.reshape(N, S),
                      status=d.status.reshape(N, S),
                      criterion_excess_db=np.asarray(np.round(rise.reshape(N, S), 6) + 0.0,
                                                     dtype=float),
                      rise_index=d.rise_index.reshape(N, S),
                      K_delta_d=np.where(st, cl.K_delta_d, 0.0),
                      K_theta_d=np.where(st, cl.K_theta_d, 0.0),
                      ay_steady=np.where(st, cl.ay_steady, 0.0),
                      dfz_peak_dtc=np.where(st, np.nan_to_num(dfz0), 0.0),
                      dfz_peak=np.where(st, np.nan_to_num(dfz), 0.0))
