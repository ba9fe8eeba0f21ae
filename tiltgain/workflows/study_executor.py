"""Run a study's chunks: in this process, on local cores, or on a Dask cluster; resume.

The study is cut into chunks (:func:`tiltgain.design.study.plan`); each runs through the
batched sweep (:func:`tiltgain.design.study.run_chunk`) and the study's non-linear checks
(:func:`run_chunk_checked`). Finished chunks are kept in a
:class:`~tiltgain.io.staging.chunk_cache.ChunkCache` by their content address, so a rerun of
the same study runs only the chunks not already done, whichever executor ran them before.

``dask.distributed`` is imported only when a scheduler address is given (the optional extra
``pip install 'tiltgain[dask]'``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np

from ..design.sampling import Samples, StudySpec
from ..design.study import CHUNK_SIZE, Chunk, ChunkResult, StudyResult, assemble, plan, run_chunk
from ..errors import EnvironmentSetupError
from ..io.staging.chunk_cache import ChunkCache
from .progress import ProgressCallback

__all__ = ["run_study", "default_jobs", "run_chunk_checked"]

ChunkArgs = tuple[StudySpec, tuple[str, ...], np.ndarray, np.ndarray]
"""The arguments of :func:`run_chunk_checked` for one chunk."""

Work = Sequence[tuple[int, ChunkArgs]]
Finish = Callable[[int, ChunkResult], None]


def default_jobs() -> int:
    """Worker processes by default: the cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not Linux
        return max(os.cpu_count() or 1, 1)


def run_chunk_checked(spec: StudySpec, keys: tuple[str, ...], values: np.ndarray,
                      variant: np.ndarray) -> ChunkResult:
    """:func:`~tiltgain.design.study.run_chunk`, then the study's non-linear checks.

    Each vehicle runs each check's manoeuvre at its speed with a fixed gain or with its own
    schedule (the sweep's gains at the breakpoint speeds, interpolated as the C header does).
    A run the model cannot integrate gets metrics 0 and the flags -1 (not run).
    """
    import dataclasses

    from ..design.study import METRICS
    from ..errors import TiltgainError
    from ..linear.controller import GainTable, controller_gains, demand_gains
    from ..linear.param_set import ParamSet
    from ..nonlinear.metrics import manoeuvre_metrics
    from ..nonlinear.runs import ControllerSetting, run_manoeuvre

    res = run_chunk(spec, keys, values, variant)
    if not spec.checks:
        return res
    n = variant.size
    out = np.zeros((n, len(spec.checks), len(METRICS)))
    speeds = np.asarray(spec.base.sweep.speeds_ms, dtype=float)
    for k in range(n):
        v = int(variant[k])
        base = spec.base if v < 0 else spec.variants[v][1]
        cols = {key: values[k:k + 1, j] for j, key in enumerate(keys)}
        vehicle = ParamSet.from_values(base.vehicle, cols).vehicle(0) if cols else base.vehicle
        cfg = dataclasses.replace(spec.base, vehicle=vehicle)
        table = None
        for c, check in enumerate(spec.checks):
            if check.gain is not None:
                gains = controller_gains(vehicle, check.speed, check.gain)
            else:
                if table is None:
                    dem = [demand_gains(vehicle, x) for x in speeds]
                    table = GainTable(speeds=speeds, K_dtheta=res.K_dtheta[k],
                                      K_delta_d=np.array([d.K_delta_d for d in dem]),
                                      K_theta_d=np.array([d.K_theta_d for d in dem]),
                                      status=tuple("ok" for _ in speeds))
                gains = table.at(check.speed)
            try:
                traj = run_manoeuvre(cfg, check.manoeuvre, check.speed,
                                     [ControllerSetting(check.label, gains)])[0]
                m = manoeuvre_metrics(traj, check.manoeuvre)
                out[k, c] = [m.peak_ay, m.min_inner_wheel_load, m.peak_dfz,
                             float(m.wheel_lifted), float(m.rolled_over)]
            except TiltgainError:
                out[k, c] = [0.0, 0.0, 0.0, -1.0, -1.0]
    out = np.where(np.isfinite(out), out, 0.0)
    return dataclasses.replace(res, metrics=out)


def run_study(spec: StudySpec, samples: Samples, *, jobs: int | None = None,
              scheduler: str | None = None, chunk_size: int = CHUNK_SIZE,
              cache: Path | None = None, progress: ProgressCallback | None = None,
              ) -> tuple[StudyResult, int]:
    """Run every chunk not already in ``cache``, and assemble the study.

    Parameters
    ----------
    spec : StudySpec
    samples : Samples
    jobs : int, optional
        Local worker processes (default: all cores this process may use); 1 runs in this
        process. Ignored with ``scheduler``.
    scheduler : str, optional
        Address of a Dask scheduler, e.g. ``tcp://10.0.0.5:8786``.
    chunk_size : int
        Vehicles per chunk (part of each chunk's address).
    cache : Path, optional
        Folder of finished chunks (created); None: nothing saved.
    progress : callable, optional
        Called as ``progress(done, total, "chunks")`` with the chunks finished (or found)
        so far, each time that number grows.

    Returns
    -------
    (StudyResult, int)
        The result and the number of chunks found in the cache.
    """
    chunks = plan(spec, samples, chunk_size)
    S = len(spec.base.sweep.speeds)
    results: list[ChunkResult | None] = [None] * len(chunks)
    store = ChunkCache(cache) if cache is not None else None
    if store is not None:
        store.open()
        for i, c in enumerate(chunks):
            results[i] = store.load(c.key, c.stop - c.start, S, len(spec.checks))
    found = sum(r is not None for r in results)
    done = [found]
    if progress and found:
        progress(found, len(chunks), "chunks")
    todo = [i for i, r in enumerate(results) if r is None]

    def finish(i: int, result: ChunkResult) -> None:
        results[i] = result
        if store is not None:
            store.save(chunks[i].key, result)
        done[0] += 1
        if progress:
            progress(done[0], len(chunks), "chunks")

    def args(c: Chunk) -> ChunkArgs:
        return (spec, samples.keys, samples.values[c.start:c.stop],
                samples.variant[c.start:c.stop])

    if todo:
        if scheduler:
            _run_dask(scheduler, [(i, args(chunks[i])) for i in todo], finish)
        else:
            jobs = default_jobs() if jobs is None else jobs
            if jobs <= 1 or len(todo) == 1:
                for i in todo:
                    finish(i, run_chunk_checked(*args(chunks[i])))
            else:
                _run_local(min(jobs, len(todo)), [(i, args(chunks[i])) for i in todo], finish)
    finished = [r for r in results if r is not None]
    assert len(finished) == len(chunks)
    return assemble(spec, samples, chunks, finished), found


def _run_local(jobs: int, work: Work, finish: Finish) -> None:
    import concurrent.futures as cf

    with cf.ProcessPoolExecutor(max_workers=jobs) as pool:
        futures: dict[Future[ChunkResult], int] = {
            pool.submit(run_chunk_checked, *a): i for i, a in work}
        try:
            for fut in cf.as_completed(futures):
                finish(futures[fut], fut.result())
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _run_dask(address: str, work: Work, finish: Finish) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise EnvironmentSetupError("--scheduler needs dask.distributed: pip install "
                                    "'tiltgain[dask]'") from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise EnvironmentSetupError(f"--scheduler {address}: cannot connect ({exc})") \
            from None
    try:
        spec = work[0][1][0]
        spec_future = client.scatter(spec, broadcast=True)
        futures: dict[Any, int] = {
            client.submit(run_chunk_checked, spec_future, *a[1:], pure=False): i
            for i, a in work}
        for fut in as_completed(list(futures)):
            finish(futures[fut], fut.result())
    finally:
        client.close()
