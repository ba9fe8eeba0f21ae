"""Run a study's chunks: in this process, on local cores, or on a Dask cluster; resume.

The study's vehicles are cut into chunks of ``chunk_size`` in sample order and drawn chunk by
chunk (:class:`~tiltgain.design.sampling.Sampler`), so no step holds every vehicle. Each chunk
runs through the batched sweep and the study's non-linear checks
(:func:`~.study_chunk.run_chunk_checked`); a sampled vehicle that fails a cross-check of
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

import os
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ..design.sampling import STUDY_STATUS, Sampler, Samples, StudySpec
from ..design.study import CHUNK_SIZE, METRICS, ChunkResult, StudyResult
from ..io.staging.chunk_cache import ChunkCache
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
from .study_chunk import check_chunk, chunk_key, run_chunk_checked, timed_out

__all__ = ["run_study", "default_jobs", "run_chunk_checked", "StudyRunner", "chunk_key",
           "check_chunk"]
"""(``run_chunk_checked``, ``chunk_key`` and ``check_chunk`` live in :mod:`.study_chunk`.)"""


def default_jobs() -> int:
    """Worker processes by default: the cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not Linux
        return max(os.cpu_count() or 1, 1)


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
                stopped = timed_out(result) if self.cache is not None else 0
                if stopped:
                    self.notes.append(
                        f"chunk {i + 1} of {self.chunks}: {stopped} check "
                        f"run{'s' if stopped > 1 else ''} stopped at the wall-clock limit "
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
