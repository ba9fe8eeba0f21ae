"""Run a study's chunks: in this process, on local cores, or on a Dask cluster; resume.

Every finished chunk is saved at once as ``<cache>/<chunk key>.npz`` (written to a temporary
name and renamed, so a file that exists is complete). A rerun of the same study finds the
chunks already done by their content address (study digest + vehicle digests) and runs only
the rest, whichever executor ran them before.

``dask.distributed`` is imported only when a scheduler address is given (the optional extra
``pip install 'tiltgain[dask]'``).
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..design.sampling import Samples, StudySpec
from ..design.study import CHUNK_SIZE, Chunk, ChunkResult, StudyResult, assemble, plan, run_chunk
from ..errors import ConfigError, InputError

__all__ = ["run_study", "default_jobs", "Progress", "run_chunk_checked"]


def default_jobs() -> int:
    """Worker processes by default: the cores this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # pragma: no cover - not Linux
        return max(os.cpu_count() or 1, 1)


class Progress:
    """A one-line progress bar on a terminal's standard error; silent elsewhere (CI, pipes).

    Parameters
    ----------
    total : int
        Chunks in the study.
    enabled : bool or None
        None: on when standard error is a terminal and ``CI`` is not set.
    """

    def __init__(self, total: int, enabled: bool | None = None, stream=None):
        self.stream = stream or sys.stderr
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)()) and not \
                os.environ.get("CI")
        self.enabled = enabled and total > 0
        self.total, self.done = total, 0

    def step(self, n: int = 1) -> None:
        self.done += n
        if self.enabled:
            width = 30
            filled = int(width * self.done / self.total)
            self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] "
                              f"{self.done}/{self.total} chunks")
            self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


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


def _save(path: Path, result: ChunkResult) -> None:
    fd, tmp = tempfile.mkstemp(prefix=".chunk-", suffix=".npz", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            extra = {} if result.metrics is None else {"metrics": result.metrics}
            np.savez(fh, K_dtheta=result.K_dtheta, status=result.status,
                     excess_db=result.excess_db, dfz_ratio=result.dfz_ratio, **extra)  # type: ignore[arg-type]
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _load(path: Path, n: int, S: int, checks: int) -> ChunkResult | None:
    try:
        with np.load(path) as z:
            r = ChunkResult(K_dtheta=z["K_dtheta"], status=z["status"],
                            excess_db=z["excess_db"], dfz_ratio=z["dfz_ratio"],
                            metrics=z["metrics"] if "metrics" in z.files else None)
    except (OSError, ValueError, KeyError, EOFError):
        return None  # unreadable: run it again
    if r.K_dtheta.shape != (n, S):
        return None
    if checks and (r.metrics is None or r.metrics.shape[:2] != (n, checks)):
        return None
    return r


def run_study(spec: StudySpec, samples: Samples, *, jobs: int | None = None,
              scheduler: str | None = None, chunk_size: int = CHUNK_SIZE,
              cache: Path | None = None, on_chunk: Callable[[int], None] | None = None,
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
    on_chunk : callable, optional
        Called with the number of chunks finished (or found) each time.

    Returns
    -------
    (StudyResult, int)
        The result and the number of chunks found in the cache.
    """
    chunks = plan(spec, samples, chunk_size)
    S = len(spec.base.sweep.speeds)
    results: list[ChunkResult | None] = [None] * len(chunks)
    if cache is not None:
        try:
            cache.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(str(cache), "", f"cannot create ({exc.strerror})") from None
        for i, c in enumerate(chunks):
            path = cache / f"{c.key}.npz"
            if path.exists():
                results[i] = _load(path, c.stop - c.start, S, len(spec.checks))
    found = sum(r is not None for r in results)
    if on_chunk and found:
        on_chunk(found)
    todo = [i for i, r in enumerate(results) if r is None]

    def finish(i: int, result: ChunkResult) -> None:
        results[i] = result
        if cache is not None:
            _save(cache / f"{chunks[i].key}.npz", result)
        if on_chunk:
            on_chunk(1)

    def args(c: Chunk):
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
    done = [r for r in results if r is not None]
    assert len(done) == len(chunks)
    return assemble(spec, samples, chunks, done), found


def _run_local(jobs: int, work, finish) -> None:
    import concurrent.futures as cf

    with cf.ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(run_chunk_checked, *a): i for i, a in work}
        try:
            for fut in cf.as_completed(futures):
                finish(futures[fut], fut.result())
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _run_dask(address: str, work, finish) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise InputError("--scheduler needs dask.distributed: pip install 'tiltgain[dask]'") \
            from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {address}: cannot connect ({exc})") from None
    try:
        spec = work[0][1][0]
        spec_future = client.scatter(spec, broadcast=True)
        futures = {client.submit(run_chunk_checked, spec_future, *a[1:], pure=False): i
                   for i, a in work}
        for fut in as_completed(list(futures)):
            finish(futures[fut], fut.result())
    finally:
        client.close()
