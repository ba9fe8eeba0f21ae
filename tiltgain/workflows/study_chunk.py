"""One chunk of a study: what a worker runs on it, its content address, and what a chunk read
back from the cache must hold.

:func:`run_chunk_checked` sweeps the vehicles of a chunk (:func:`tiltgain.design.study.
run_chunk`; a sampled vehicle that fails a cross-check of the vehicle file is not swept: its
rows get the status ``inconsistent``) and runs the study's non-linear checks on them, a pure
function of picklable arguments. :func:`chunk_key` is the chunk's address in the cache;
:func:`check_chunk` what makes a chunk read back unusable; :func:`timed_out` counts the check
runs the wall-clock limit stopped (a chunk holding one is not kept: the limit and the
machine's load are not properties of the vehicle). :mod:`.study_executor` runs the chunks.
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from .. import __version__
from ..design.sampling import INCONSISTENT, STUDY_STATUS, Samples, StudySpec, sample_checks
from ..design.study import (
    CHUNK_FORMAT,
    METRICS,
    NOT_RUN,
    RUN_FAILED,
    RUN_TIMED_OUT,
    ChunkResult,
    run_chunk,
)
from ..io.staging.chunk_cache import CACHE_FORMAT

__all__ = ["run_chunk_checked", "chunk_key", "check_chunk", "timed_out"]

_CODE = {name: i for i, name in enumerate(STUDY_STATUS)}
_NO_GAIN = (_CODE["unstable"], _CODE[INCONSISTENT])
_TABLED = (_CODE["ok"], _CODE["held"], _CODE["least-rise"])
"""Statuses of the rows a table holds (a schedule to check)."""


def run_chunk_checked(spec: StudySpec, keys: tuple[str, ...], values: np.ndarray,
                      variant: np.ndarray) -> ChunkResult:
    """Sweep the vehicles of one chunk and run the study's non-linear checks on them (a pure
    function of picklable arguments: what a worker runs).

    A vehicle that fails a cross-check is not swept: status ``inconsistent`` at every speed,
    gains, excesses, ratios and metrics 0 (the tables leave them empty). Each other vehicle
    runs each check's manoeuvre at its speed with a fixed gain or with its own schedule (the
    sweep's gains at the breakpoint speeds, interpolated as the C header does). A check
    without a finished run gets metrics 0, ``wheel_lifted`` -1 and ``rolled_over`` the
    reason (:data:`~tiltgain.design.study.NOT_RUN`, ``RUN_FAILED``, ``RUN_TIMED_OUT``).
    """
    n, S = variant.size, len(spec.base.sweep.speeds)
    failed = sample_checks(spec, Samples(keys, values, variant, ()))
    ok = np.flatnonzero(failed < 0)
    if ok.size == n:
        res = run_chunk(spec, keys, values, variant)
    else:
        res = ChunkResult(K_dtheta=np.zeros((n, S)),
                          status=np.full((n, S), _CODE[INCONSISTENT], dtype=np.int8),
                          excess_db=np.zeros((n, S)), dfz_ratio=np.zeros((n, S)))
        if ok.size:
            part = run_chunk(spec, keys, values[ok], variant[ok])
            for name in ("K_dtheta", "status", "excess_db", "dfz_ratio"):
                getattr(res, name)[ok] = getattr(part, name)
    if not spec.checks:
        return res
    out = np.zeros((n, len(spec.checks), len(METRICS)))
    for k in ok.tolist():
        out[k] = _checks_of(spec, keys, values[k], int(variant[k]), res.K_dtheta[k],
                            bool(np.all(np.isin(res.status[k], _TABLED))))
    out = np.where(np.isfinite(out), out, 0.0)
    return dataclasses.replace(res, metrics=out)


def _checks_of(spec: StudySpec, keys: tuple[str, ...], values: np.ndarray, variant: int,
               gains: np.ndarray, tabled: bool = True) -> np.ndarray:
    """The metrics of every check of one vehicle (shape (checks, len(METRICS))); a check of
    its own schedule is not run (flags -1) unless every row is one a table holds
    (``tabled``: no unstable row, no infeasible one under ``fail``)."""
    from ..errors import TiltgainError, TimeLimitError
    from ..linear.controller import GainTable, controller_gains, schedule_demand_gains
    from ..linear.param_set import ParamSet
    from ..nonlinear.compiled import available
    from ..nonlinear.metrics import manoeuvre_metrics
    from ..nonlinear.runs import ControllerSetting, run_manoeuvre

    base = spec.base if variant < 0 else spec.variants[variant][1]
    cols = {key: values[j:j + 1] for j, key in enumerate(keys)}
    vehicle = ParamSet.from_values(base.vehicle, cols).vehicle(0) if cols else base.vehicle
    cfg = dataclasses.replace(spec.base, vehicle=vehicle)
    speeds = np.asarray(spec.base.sweep.speeds_ms, dtype=float)
    out = np.zeros((len(spec.checks), len(METRICS)))
    table = None
    engine = spec.engine
    if engine == "compiled" and not available():   # a Dask worker without numba: the same
        engine = "python"                            # results, in Python
    for c, check in enumerate(spec.checks):
        if check.gain is not None:
            setting = controller_gains(vehicle, check.speed, check.gain)
        elif not tabled:     # `tiltgain sweep` writes no table of this vehicle
            out[c] = [0.0, 0.0, 0.0, -1.0, NOT_RUN]
            continue
        else:
            if table is None:        # the vehicle's own schedule, as its table holds it
                kdd, ktd = schedule_demand_gains(vehicle, speeds, gains)
                table = GainTable(speeds=speeds, K_dtheta=gains, K_delta_d=kdd, K_theta_d=ktd,
                                  status=tuple("ok" for _ in speeds))
            setting = table.at(check.speed)
        try:
            traj = run_manoeuvre(cfg, check.manoeuvre, check.speed,
                                 [ControllerSetting(check.label, setting)],
                                 time_limit=spec.time_limit, engine=engine)[0]
            m = manoeuvre_metrics(traj, check.manoeuvre)
            out[c] = [m.peak_ay, m.min_inner_wheel_load, m.peak_dfz, float(m.wheel_lifted),
                      float(m.rolled_over)]
        except TimeLimitError:      # the machine's matter: never kept in the cache
            out[c] = [0.0, 0.0, 0.0, -1.0, RUN_TIMED_OUT]
        except TiltgainError:       # the vehicle's: a result
            out[c] = [0.0, 0.0, 0.0, -1.0, RUN_FAILED]
    return out


def chunk_key(spec_digest: str, samples: Samples) -> str:
    """The content address of a chunk: SHA-256 of the cache format, the results' format
    (:data:`~tiltgain.design.study.CHUNK_FORMAT`), the tool's version, the study's digest, the
    chunk's position and the digest of its sampled values."""
    h = hashlib.sha256(f"{CACHE_FORMAT}\nresults {CHUNK_FORMAT}\ntiltgain {__version__}\n"
                       f"{spec_digest}\n"
                       f"{samples.start}+{samples.size}\n".encode())
    h.update(samples.content_digest().encode())
    return h.hexdigest()


def check_chunk(spec: StudySpec, samples: Samples, result: ChunkResult) -> str | None:
    """What makes a chunk read back from the cache unusable, or None.

    Its statuses must be codes of :data:`~tiltgain.design.sampling.STUDY_STATUS`, the
    ``inconsistent`` ones exactly the vehicles that fail a cross-check; every number finite;
    gains in [0, k_max] (0 where there is none), excesses and ratios >= 0, the check flags
    0 or 1 (a finished run) or ``wheel_lifted`` -1 with ``rolled_over``
    :data:`~tiltgain.design.study.NOT_RUN` or :data:`~tiltgain.design.study.RUN_FAILED` (a
    run stopped at the time limit is never kept).
    """
    status = result.status
    if status.min(initial=0) < 0 or status.max(initial=0) >= len(STUDY_STATUS):
        return "holds a status code that no study writes"
    failed = sample_checks(spec, samples) >= 0
    if not np.array_equal(np.all(status == _CODE[INCONSISTENT], axis=1), failed) or \
            np.any((status == _CODE[INCONSISTENT]) & ~failed[:, None]):
        return "marks other vehicles inconsistent than the vehicle checks do"
    arrays = [result.K_dtheta, result.excess_db, result.dfz_ratio]
    if result.metrics is not None:
        arrays.append(result.metrics)
    if not all(np.all(np.isfinite(a)) for a in arrays):
        return "holds a number that is not finite"
    no_gain = np.isin(status, _NO_GAIN)
    K = result.K_dtheta
    if np.any(K < 0) or np.any(K > spec.base.sweep.k_max) or np.any(K[no_gain] != 0):
        return f"holds a gain outside [0, {spec.base.sweep.k_max:g}]"
    if np.any(result.dfz_ratio < 0):   # (an excess may be negative: a margin)
        return "holds a negative load-transfer ratio"
    if result.metrics is not None:
        lifted, rolled = result.metrics[:, :, 3], result.metrics[:, :, 4]
        finished = np.isin(lifted, (0.0, 1.0)) & np.isin(rolled, (0.0, 1.0))
        not_finished = (lifted == -1.0) & np.isin(rolled, (NOT_RUN, RUN_FAILED))
        if not np.all(finished | not_finished):
            return "holds check flags that no study writes"
    return None


def timed_out(result: ChunkResult) -> int:
    """Check runs of a chunk stopped at the wall-clock limit (such a chunk is not kept)."""
    if result.metrics is None:
        return 0
    return int(np.count_nonzero(result.metrics[:, :, 4] == RUN_TIMED_OUT))
