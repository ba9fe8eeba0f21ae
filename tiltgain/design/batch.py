"""The gain sweep of N vehicles at S speeds in numpy passes: optimiser, policy, row figures.

One core for every sweep of the package (:func:`tiltgain.design.sweep.sweep` is N = 1, a
study chunk or a sensitivity batch is N vehicles): the closed loop of every (vehicle, speed)
row comes from one evaluation of the linear model (:mod:`tiltgain.linear.response`), then

1. each row's minimum gain is found exactly (:func:`~.rowsolve.optimise_rows`: :mod:`.intervals`
   for ``no-rise`` and ``below-demand``, :mod:`.monotone` for ``monotone``) — without the
   least-rise search;
2. the ``sweep.infeasible`` policy decides the rows that miss the criterion (:func:`decide`):
   ``hold`` gives them the gain at the nearest feasibility boundary on their side
   (:mod:`.boundary`: K* at V*, a gain that does not depend on the table's speeds), status
   ``held``; ``least-rise`` the gain of least worst excess; ``fail`` leaves them
   ``infeasible``;
3. only the rows whose table gain is the least-rise gain are bisected on the level (all rows
   of all blocks in one loop): under ``hold`` no work is spent on a gain that is thrown away.

Statuses are indices into :data:`tiltgain.design.schedule.STATUSES`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..config import Config
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray
from ..linear.response import ClosedLoop, open_loop
from ..linear.vehicle_system import model_blocks, steering_loop
from ..units import ms_to_kmh
from .boundary import find_boundaries
from .feasibility import Boundary
from .optimiser import IntArray
from .rows import row_excess_db
from .rowsolve import (
    INFEASIBLE,
    LEAST_RISE,
    OK,
    UNSTABLE,
    Decided,
    Rows,
    closed_loops,
    held_rise,
    optimise_rows,
    search_least_rise,
    search_reference,
)
from .schedule import STATUSES, frequency_grid

__all__ = ["BatchSweep", "POLICY_NONE", "BLOCK", "UNSTABLE", "hold_gains", "decide",
           "batch_sweep"]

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
        Chosen Kδθ [rad/rad], shape (N, S); 0 where the model is unstable.
    status : ndarray of int
        Index into :data:`~tiltgain.design.schedule.STATUSES`, shape (N, S): ``unstable``
        where the linear model cannot be used, or where, under the ``coupled`` servo, the
        steering loop through the tilt error is unstable at the chosen gain (which is kept;
        :func:`~tiltgain.linear.vehicle_system.steering_loop`).
    criterion_excess_db : ndarray
        Worst ratio of the criterion at the chosen gain [dB], shape (N, S), as a row writes
        it (:func:`~tiltgain.design.rows.row_excess_db`: > tol where not ok).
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


def hold_gains(rows_kmh: Sequence[float], status: IntArray,
               boundaries: Sequence[Sequence[Boundary]]) -> FloatArray:
    """The gain ``hold`` gives each row that misses the criterion: that of the nearest
    feasibility boundary whose infeasible side holds the row (NaN where none does).

    Parameters
    ----------
    rows_kmh : sequence of float
        The table's speeds [km/h], shape (S,).
    status : ndarray of int
        Shape (N, S).
    boundaries : sequence of sequences of Boundary
        Per vehicle (:func:`~.boundary.find_boundaries`).
    """
    v = np.asarray(rows_kmh, dtype=float)
    out = np.full(status.shape, np.nan)
    for i, found in enumerate(boundaries):
        for j in np.flatnonzero(status[i] == INFEASIBLE):
            near = [(abs(b.speed_kmh - v[j]), -b.speed_kmh, b.gain) for b in found
                    if (b.infeasible_side == "below") == (v[j] < b.speed_kmh)]
            if near:
                out[i, j] = min(near)[2]  # nearest; on a tie the higher speed
    return out


def decide(config: Config, rows: Rows, d: Decided, policy: str,
           held: FloatArray | None = None) -> BoolArray:
    """Step 2: the policy's status and gain of every row that misses the criterion.

    Updates ``d`` in place (held rows get the gain of ``held``, from :func:`hold_gains`, and
    the worst ratio there) and returns the rows whose table gain is the least-rise gain (to be
    searched, step 3).
    """
    bad = d.status == INFEASIBLE
    if policy == "hold" and np.any(bad) and held is not None:
        gains = np.asarray(held, dtype=float).reshape(-1)
        idx = np.flatnonzero(bad & np.isfinite(gains))
        held_rise(config, rows, d, idx, gains[idx])
    elif policy == "least-rise":
        d.status[bad] = LEAST_RISE
    # The least-rise gain is the table's gain where the row stays undecided or is least-rise.
    return np.asarray((d.status == INFEASIBLE) | (d.status == LEAST_RISE)) & ~d.feasible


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
        Fixed demand gains per speed [rad/(m/s²)] for every vehicle (a robust schedule's);
        ``hold`` then has no feasibility boundaries to hold at (the rows stay infeasible).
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
    kmh = [round(float(ms_to_kmh(x)), 9) for x in speeds]
    parts = []
    for i in range(0, params.size, block):
        p = params.take(np.arange(i, min(i + block, params.size))) if params.size > block \
            else params
        ol = open_loop(model_blocks(p, speeds), freq, with_dfz)
        cl, dtc = closed_loops(config, ol, p, demand_gains, with_dfz)
        rows = Rows.of(cl, ol.stable)
        parts.append((rows, optimise_rows(config, rows), cl, dtc, ol))
    held: FloatArray | None = None
    if policy == "hold" and demand_gains is None:
        status = np.concatenate([d.status.reshape(rows.shape) for rows, d, *_ in parts])
        if np.any(status == INFEASIBLE):   # every vehicle's boundaries in one search
            ok = status == OK
            need = np.any(status == INFEASIBLE, axis=1)
            held = hold_gains(kmh, status, find_boundaries(config, params, kmh, ok, need))
    pending = []
    start = 0
    for rows, d, *_ in parts:
        n = rows.shape[0]
        need_lr = decide(config, rows, d, policy,
                         None if held is None else held[start:start + n])
        start += n
        if s.criterion == "monotone":
            search_least_rise(config, rows, d, need_lr)
        else:
            pending.append((rows, d, np.flatnonzero(need_lr)))
    search_reference(config, pending)
    for rows, d, _, _, ol in parts:
        # the coupled servo's steering loop at the table's gains (a sweep raises ModelError)
        loop_ok, _ = steering_loop(ol.blocks, d.gain.reshape(rows.shape))
        d.status[~loop_ok & (d.status != UNSTABLE)] = UNSTABLE
    out = [_block_result(rows, d, cl, dtc, ol.stable, s.tol) for rows, d, cl, dtc, ol in parts]
    fields = {name: np.concatenate([getattr(o, name) for o in out], axis=0)
              for name in BatchSweep.__dataclass_fields__ if name not in ("speeds", "freq_hz")}
    return BatchSweep(speeds=speeds, freq_hz=freq, **fields)


def _block_result(rows: Rows, d: Decided, cl: ClosedLoop, dtc: ClosedLoop, stable: BoolArray,
                  tol_db: float) -> BatchSweep:
    N, S = rows.shape
    st = np.broadcast_to(stable, (N, S))
    gain = d.gain.reshape(N, S)
    if cl.dfz_dtc is not None and cl.dfz_per_gain is not None and dtc.dfz_dtc is not None:
        dfz0 = np.max(np.abs(dtc.dfz_dtc), axis=2)
        if cl.den_per_gain is None:
            dfz = np.max(np.abs(cl.dfz_dtc + gain[..., None] * cl.dfz_per_gain), axis=2)
        else:
            dfz = np.max(np.abs(cl.dfz_at(gain)), axis=2)
    else:
        dfz0 = dfz = np.zeros((N, S))
    return BatchSweep(speeds=np.zeros(0), freq_hz=np.zeros(0), K_dtheta=d.gain.reshape(N, S),
                      status=d.status.reshape(N, S),
                      criterion_excess_db=row_excess_db(d.rise_db.reshape(N, S),
                                                        d.status.reshape(N, S) == OK, tol_db),
                      rise_index=d.rise_index.reshape(N, S),
                      K_delta_d=np.where(st, cl.delta_d_at(gain), 0.0),
                      K_theta_d=np.where(st, cl.K_theta_d, 0.0),
                      ay_steady=np.where(st, cl.ay_steady_at(gain), 0.0),
                      dfz_peak_dtc=np.where(st, np.nan_to_num(dfz0), 0.0),
                      dfz_peak=np.where(st, np.nan_to_num(dfz), 0.0))
