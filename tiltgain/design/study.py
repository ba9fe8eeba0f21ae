"""Studies: every sampled vehicle through the sweep, in chunks that can run anywhere.

:func:`run_chunk` sweeps the vehicles of one chunk, a pure function of picklable arguments
that a process pool or a Dask worker calls (:mod:`tiltgain.workflows.study_executor` cuts
the study into chunks, addresses them and puts them back in sample order). The results do not
depend on the chunk size, the number of workers or where a chunk ran (the batched core is
deterministic row by row).

Each vehicle is swept with its own demand law, as ``tiltgain sweep`` would sweep its file,
and its rows that miss the criterion are decided by the base file's ``sweep.infeasible``
(``held`` at the vehicle's feasibility boundary, ``least-rise``, or left ``infeasible`` under
``fail``: a study writes no schedule, so such rows are reported, not refused). The load-
transfer ratio is against the paper's DTC (kinematic law, Kδθ = 0), as in ``tiltgain sweep``.
Nothing here reads or writes files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..linear.param_set import ParamSet
from .batch import batch_sweep
from .sampling import StudySpec

__all__ = ["ChunkResult", "StudyResult", "CHUNK_SIZE", "CHUNK_FORMAT", "METRICS", "NOT_RUN",
           "RUN_FAILED", "RUN_TIMED_OUT", "run_chunk"]

CHUNK_SIZE = 250
"""Vehicles per chunk: about 0.2 s of work on one core, small enough to spread over workers
and to lose little when a study is interrupted, large enough that the scheduling overhead per
task (a few ms for a Dask task) stays below 5 %."""

CHUNK_FORMAT = "7"
"""Version of what a chunk's results mean, part of its key (chunks of other versions are not
reused): 2 = statuses held/least-rise by ``sweep.infeasible`` and load-transfer ratios against
the paper's DTC; 3 = status codes are indices into
:data:`~tiltgain.design.sampling.STUDY_STATUS` (``inconsistent`` for vehicles that fail a
cross-check); 4 = held rows at the feasibility boundary's gain; 5 = the codes follow
:data:`~tiltgain.design.schedule.STATUSES` (ok, held, least-rise, infeasible, unstable), then
``inconsistent``; 6 = a check of the vehicle's own schedule is not run (flags -1) where that
schedule has a row no table holds (unstable, infeasible under ``fail``); 7 = a check run that
failed has ``rolled_over`` :data:`RUN_FAILED` (-2), told apart from one not run (-1)."""

METRICS = ("peak_ay", "min_inner_load", "peak_dfz", "wheel_lifted", "rolled_over")
"""Metrics of each non-linear check: peak |ay| [m/s²], smallest rear wheel load [N], peak
|ΔFz| [N], whether a wheel lifted and whether the vehicle rolled over [0/1]. A check without a
finished run has ``wheel_lifted`` -1, the numbers 0 and ``rolled_over`` one of
:data:`NOT_RUN`, :data:`RUN_FAILED`, :data:`RUN_TIMED_OUT`."""

NOT_RUN = -1.0
"""``rolled_over`` of a check not run: the vehicle's own schedule has a row no table holds."""
RUN_FAILED = -2.0
"""``rolled_over`` of a run the non-linear model or its solver could not finish (a property
of the vehicle: kept in the cache as a result)."""
RUN_TIMED_OUT = -3.0
"""``rolled_over`` of a run stopped at the wall-clock limit (:class:`~tiltgain.errors.
TimeLimitError`): a matter of the machine, not of the vehicle, so a chunk holding one is never
kept in the cache (a later run computes it)."""


@dataclass(frozen=True)
class ChunkResult:
    """The sweep of the vehicles of one chunk, arrays of shape (n, S); ``metrics`` of the
    non-linear checks, shape (n, checks, len(METRICS))."""

    K_dtheta: np.ndarray
    status: np.ndarray
    excess_db: np.ndarray
    dfz_ratio: np.ndarray
    metrics: np.ndarray | None = None


@dataclass(frozen=True)
class StudyResult:
    """Every vehicle of a study and its schedule.

    Attributes
    ----------
    name, digest, method : str
    keys : tuple of str
        Sampled parameters.
    values : ndarray
        Shape (N, len(keys)) [SI].
    variants : tuple of str
        Variant label of each vehicle.
    digests : tuple of str
    speeds : ndarray
        [m/s], shape (S,).
    K_dtheta : ndarray
        [rad/rad], shape (N, S).
    status : ndarray of str
        ``ok``, ``held``, ``least-rise``, ``infeasible``, ``unstable`` or ``inconsistent``
        (see :data:`~tiltgain.design.sampling.STUDY_STATUS`), shape (N, S).
    excess_db : ndarray
        Excess over the criterion at the chosen gain [dB], shape (N, S).
    dfz_ratio : ndarray
        Peak |ΔFz/ayd| at the chosen gain over that of DTC [1], shape (N, S) (0 where
        unstable).
    checks : tuple of str
        Labels of the non-linear checks.
    metrics : ndarray
        Shape (N, len(checks), len(METRICS)).
    """

    name: str
    digest: str
    method: str
    keys: tuple[str, ...]
    values: np.ndarray
    variants: tuple[str, ...]
    digests: tuple[str, ...]
    speeds: np.ndarray
    K_dtheta: np.ndarray
    status: np.ndarray
    excess_db: np.ndarray
    dfz_ratio: np.ndarray
    checks: tuple[str, ...] = ()
    metrics: np.ndarray | None = None


def run_chunk(spec: StudySpec, keys: tuple[str, ...], values: np.ndarray,
              variant: np.ndarray) -> ChunkResult:
    """Sweep the vehicles of one chunk (a pure function: what a worker runs).

    Parameters
    ----------
    spec : StudySpec
    keys : tuple of str
    values : ndarray
        Shape (n, len(keys)) [SI].
    variant : ndarray of int
        Shape (n,); -1 for the base vehicle.

    Returns
    -------
    ChunkResult
    """
    cfg = spec.base
    n, S = variant.size, len(cfg.sweep.speeds)
    K = np.zeros((n, S))
    status = np.zeros((n, S), dtype=np.int8)
    excess = np.zeros((n, S))
    ratio = np.zeros((n, S))
    for v in np.unique(variant):
        pos = np.flatnonzero(variant == v)
        base = cfg if v < 0 else spec.variants[int(v)][1]
        cols = {k: values[pos, j] for j, k in enumerate(keys)}
        params = ParamSet.from_values(base.vehicle, cols) if cols else ParamSet(
            base.vehicle, {}, pos.size)
        res = batch_sweep(cfg, params)
        K[pos], status[pos], excess[pos] = res.K_dtheta, res.status, res.criterion_excess_db
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(res.dfz_peak_dtc > 0, res.dfz_peak / res.dfz_peak_dtc, 0.0)
        ratio[pos] = np.where(np.isfinite(r), r, 0.0)
    return ChunkResult(K_dtheta=K, status=status, excess_db=excess, dfz_ratio=ratio)
