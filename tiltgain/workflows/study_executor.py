"""Run a study's chunks: in this process, on local cores, or on a Dask cluster; resume.

The study's vehicles are cut into chunks of ``chunk_size`` in sample order and drawn chunk by
chunk (:class:`~tiltgain.design.sampling.Sampler`), so no step holds every vehicle. Each chunk
runs through the batched sweep (:func:`tiltgain.design.study.run_chunk`) and the study's
non-linear checks (:func:`run_chunk_checked`); a sampled vehicle that fails a cross-check of
the vehicle file (:func:`~tiltgain.design.sampling.sample_checks`) is not swept: its rows get
the status ``inconsistent``. :class:`StudyRunner` hands the finished chunks back in sample
order as they finish, with at most a few chunks per worker in flight, so a study of any size
runs in bounded memory.

Finished chunks are kept in a :class:`~tiltgain.io.staging.chunk_cache.ChunkCache` under
their content address (:func:`chunk_key`: the study's digest, the chunk's position and the
digest of its sampled values), so a rerun runs only the chunks not already done, whichever
executor ran them before. A chunk in which a check run was stopped at the wall-clock limit
is not kept: that failure belongs to the machine and its load, not to the vehicle, and a
later run computes the chunk again (a run the model itself cannot finish is a result, and
kept). A chunk read back is checked (its digest by the cache, its meaning
here: statuses, gains in range, shapes); one that fails is run again and said so.

``dask.distributed`` is imported only when a scheduler address is given (the optional extra
``pip install 'tiltgain[dask]'``); the address is checked first (:func:`scheduler_address`),
the connection must answer within ``scheduler_timeout``, and a worker lost mid-study is
replaced by the cluster (its chunks run on the others). A local worker process that dies
is replaced too (:data:`~.study_backends.RESTARTS` times), and the finished chunks stay in
the cache.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from .. import __version__
from ..design.sampling import (
    INCONSISTENT,
    STUDY_STATUS,
    Sampler,
    Samples,
    StudySpec,
    sample_checks,
)
from ..design.study import (
    CHUNK_FORMAT,
    CHUNK_SIZE,
    METRICS,
    NOT_RUN,
    RUN_FAILED,
    RUN_TIMED_OUT,
    ChunkResult,
    StudyResult,
    run_chunk,
)
from ..io.staging.chunk_cache import CACHE_FORMAT, ChunkCache
from .progress import ProgressCallback
from .study_backends import (
    SCHEDULER_TIMEOUT,
    _Backend,
    _connect,
    _Dask,
    _InProcess,
    _LocalPool,
    scheduler_address,
)

__all__ = ["run_study", "default_jobs", "run_chunk_checked", "StudyRunner", "chunk_key",
           "check_chunk"]

_CODE = {name: i for i, name in enumerate(STUDY_STATUS)}
_NO_GAIN = (_CODE["unstable"], _CODE[INCONSISTENT])
_TABLED = (_CODE["ok"], _CODE["held"], _CODE["least-rise"])
"""Statuses of the rows a table holds (a schedule to check)."""


def default_jobs() -> int:
    """Worker processes by default: the cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not Linux
        return max(os.cpu_count() or 1, 1)


# --------------------------------------------------------------------------------------------
# One chunk.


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


# --------------------------------------------------------------------------------------------
# The study.


class StudyRunner:
    """The chunks of a study in sample order, run or found in the cache as they are needed.

    Iterating gives ``(samples, result)`` for every chunk in order; at most a few chunks per
    worker are sampled, in flight or finished but not yet handed on, so memory does not
    grow with the study.

    Parameters
    ----------
    spec : StudySpec
    samples : Samples, optional
        The vehicles to run (default: the study's own, drawn chunk by chunk).
    jobs : int, optional
        Local worker processes (default: all cores this process may use); 1 runs in this
        process. Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask scheduler (:func:`scheduler_address`).
    scheduler_timeout : float
        Seconds the scheduler has to answer.
    chunk_size : int
        Vehicles per chunk (part of each chunk's address).
    cache : ChunkCache, optional
        An open cache; None: nothing is kept.
    progress : callable, optional
        Called as ``progress(done, total, "chunks")`` each time that number grows.
    fn : callable
        What a worker runs on a chunk (the tests put a failing one in).

    Attributes
    ----------
    chunks : int
    found : int
        Chunks found finished in the cache.
    notes : list of str
        What went wrong and was mended (a damaged chunk run again).
    """

    def __init__(self, spec: StudySpec, samples: Samples | None = None, *,
                 jobs: int | None = None, scheduler: str | None = None,
                 scheduler_timeout: float = SCHEDULER_TIMEOUT, chunk_size: int = CHUNK_SIZE,
                 cache: ChunkCache | None = None, progress: ProgressCallback | None = None,
                 fn: Callable[..., ChunkResult] = run_chunk_checked):
        self.spec = spec
        self.samples = samples
        self.size = samples.size if samples is not None else spec.size
        self.chunk_size = max(int(chunk_size), 1)
        self.chunks = -(-self.size // self.chunk_size)
        self.jobs = default_jobs() if jobs is None else max(int(jobs), 1)
        self.scheduler = scheduler_address(scheduler) if scheduler is not None else None
        self.scheduler_timeout = scheduler_timeout
        self.cache = cache
        self.progress = progress
        self.fn = fn
        self.found = 0
        self.notes: list[str] = []
        self._client: Any = None
        if self.scheduler:       # connect before any work: a bad scheduler fails at once
            self._client = _connect(self.scheduler, scheduler_timeout)

    def _take(self, sampler: Sampler | None, i: int) -> Samples:
        start, stop = i * self.chunk_size, min((i + 1) * self.chunk_size, self.size)
        if sampler is not None:
            return sampler.take(start, stop)
        assert self.samples is not None
        s = self.samples
        return Samples(keys=s.keys, values=s.values[start:stop], variant=s.variant[start:stop],
                       labels=s.labels[start:stop], bases=s.bases, start=start)

    def _backend(self) -> _Backend:
        if self._client is not None:
            client, self._client = self._client, None
            return _Dask(client, self.spec, self.fn)
        if self.jobs <= 1 or self.chunks <= 1:
            return _InProcess(self.fn)
        return _LocalPool(min(self.jobs, self.chunks), self.fn)

    def __iter__(self) -> Iterator[tuple[Samples, ChunkResult]]:
        spec, S, C = self.spec, len(self.spec.base.sweep.speeds), len(self.spec.checks)
        digest = spec.digest()
        sampler = Sampler(spec) if self.samples is None else None
        backend: _Backend | None = None
        ready: dict[int, tuple[Samples, ChunkResult]] = {}    # finished, not yet handed on
        flying: dict[int, tuple[Samples, str]] = {}           # running
        done = cursor = nxt = 0
        failed = True
        try:
            while cursor < self.chunks:
                window = 4 * (backend.workers if backend is not None else self.jobs) + 2
                before = done
                while nxt < self.chunks and len(ready) + len(flying) < window:
                    samples = self._take(sampler, nxt)
                    key = chunk_key(digest, samples)
                    result = self._cached(key, samples, S, C, nxt)
                    if result is not None:
                        ready[nxt] = (samples, result)
                        self.found += 1
                        done += 1
                    else:
                        if backend is None:
                            backend = self._backend()
                        backend.submit(nxt, (spec, samples.keys, samples.values,
                                             samples.variant))
                        flying[nxt] = (samples, key)
                    nxt += 1
                if self.progress and done > before:
                    self.progress(done, self.chunks, "chunks")
                if cursor in ready:
                    yield ready.pop(cursor)
                    cursor += 1
                    continue
                assert backend is not None and flying
                i, result = backend.next_done()
                samples, key = flying.pop(i)
                timed_out = _timed_out(result)
                if timed_out:
                    self.notes.append(
                        f"chunk {i + 1} of {self.chunks}: {timed_out} check "
                        f"run{'s' if timed_out > 1 else ''} stopped at the wall-clock limit "
                        "(TILTGAIN_TIME_LIMIT, 300 s by default): their cells are empty, and "
                        "the chunk is not kept in the cache (a rerun computes it)")
                elif self.cache is not None:
                    problem = self.cache.save(key, result)
                    if problem:
                        self.notes.append(f"chunk {i + 1} of {self.chunks} {problem}")
                ready[i] = (samples, result)
                done += 1
                if self.progress:
                    self.progress(done, self.chunks, "chunks")
            failed = False
        finally:
            if backend is not None:
                if failed:
                    _quietly(lambda: backend.close(wait=False))
                else:
                    backend.close()
            if self._client is not None:
                _quietly(self._client.close)
                self._client = None

    def _cached(self, key: str, samples: Samples, speeds: int, checks: int,
                i: int) -> ChunkResult | None:
        if self.cache is None or not self.cache.has(key):
            return None
        result, problem = self.cache.load(key, samples.size, speeds, checks)
        if result is not None:
            problem = check_chunk(self.spec, samples, result)
        if problem is None:
            return result
        self.notes.append(f"chunk {i + 1} of {self.chunks} in the cache "
                          f"({self.cache.path(key).name[:16]}...) {problem}; it was run again")
        return None


def _timed_out(result: ChunkResult) -> int:
    """Check runs of a chunk stopped at the wall-clock limit (such a chunk is not kept)."""
    if result.metrics is None:
        return 0
    return int(np.count_nonzero(result.metrics[:, :, 4] == RUN_TIMED_OUT))


def _quietly(close: Callable[[], None]) -> None:
    """Close a backend after a failure; a second error while closing would hide the first."""
    try:
        close()
    except Exception:  # noqa: BLE001 - the first error is the one to report
        pass


def run_study(spec: StudySpec, samples: Samples | None = None, *, jobs: int | None = None,
              scheduler: str | None = None, scheduler_timeout: float = SCHEDULER_TIMEOUT,
              chunk_size: int = CHUNK_SIZE, cache: Any = None,
              progress: ProgressCallback | None = None) -> tuple[StudyResult, int]:
    """Run every chunk not already in ``cache`` and put the study together in memory.

    For studies that fit in memory (tests, the Python API); ``tiltgain study`` streams the
    chunks to its tables instead (:func:`tiltgain.workflows.study.write_study`).

    Parameters
    ----------
    spec : StudySpec
    samples : Samples, optional
        Default: the study's own vehicles.
    jobs, scheduler, scheduler_timeout, chunk_size, progress
        As :class:`StudyRunner`.
    cache : Path or ChunkCache, optional
        Folder of finished chunks (created and locked for the run); None: nothing saved.

    Returns
    -------
    (StudyResult, int)
        The result and the number of chunks found in the cache.
    """
    from pathlib import Path

    store = ChunkCache(Path(cache)) if isinstance(cache, (str, Path)) else cache
    opened = isinstance(cache, (str, Path))
    if opened:
        store.open()
    try:
        runner = StudyRunner(spec, samples, jobs=jobs, scheduler=scheduler,
                             scheduler_timeout=scheduler_timeout, chunk_size=chunk_size,
                             cache=store, progress=progress)
        parts = list(runner)
    finally:
        if opened:
            store.close()
    return assemble(spec, parts), runner.found


def assemble(spec: StudySpec, parts: list[tuple[Samples, ChunkResult]]) -> StudyResult:
    """The study's result from its chunks (in sample order)."""
    S = len(spec.base.sweep.speeds)
    checks = len(spec.checks)

    def cat(name: str, dtype: Any) -> np.ndarray:
        if not parts:
            return np.zeros((0, S), dtype=dtype)
        return np.concatenate([getattr(r, name) for _, r in parts], axis=0).astype(dtype)

    keys = parts[0][0].keys if parts else tuple(spec.parameters)
    values = (np.concatenate([s.values for s, _ in parts], axis=0) if parts
              else np.zeros((0, len(keys))))
    metrics = (np.concatenate([r.metrics if r.metrics is not None else
                               np.zeros((r.K_dtheta.shape[0], 0, len(METRICS)))
                               for _, r in parts], axis=0) if parts
               else np.zeros((0, checks, len(METRICS))))
    status = np.asarray(STUDY_STATUS, dtype=object)[cat("status", int)]
    return StudyResult(name=spec.name, digest=spec.digest(), method=spec.method, keys=keys,
                       values=values,
                       variants=tuple(x for s, _ in parts for x in s.labels),
                       digests=tuple(x for s, _ in parts for x in s.digests),
                       speeds=np.asarray(spec.base.sweep.speeds_ms, dtype=float),
                       K_dtheta=cat("K_dtheta", float), status=status.astype(str),
                       excess_db=cat("excess_db", float), dfz_ratio=cat("dfz_ratio", float),
                       checks=tuple(c.label for c in spec.checks), metrics=metrics)
