"""Where a study's chunks run: the Dask scheduler's address checked and connected to within a
timeout (:func:`scheduler_address`), the allocator of the worker processes tuned
(:func:`tune_allocator`), and the three backends :class:`~.study_executor.StudyRunner` hands
chunks to: this process, a pool of local worker processes that exit with their parent, and a
Dask cluster (``dask.distributed`` imported only here, only when an address is given).
"""

from __future__ import annotations

import os
import re
import threading
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, Protocol

import numpy as np

from ..design.sampling import (
    StudySpec,
)
from ..design.study import ChunkResult
from ..errors import EnvironmentSetupError, ModelError

__all__ = ["scheduler_address", "tune_allocator", "SCHEDULER_TIMEOUT", "MMAP_THRESHOLD",
           "TRIM_THRESHOLD", "RESTARTS"]

SCHEDULER_TIMEOUT = 10.0
"""Seconds a Dask scheduler has to answer (``--scheduler-timeout``)."""
RESTARTS = 3
"""How often the local worker processes are started again after one died, before the
study stops (exit 3; the finished chunks are kept)."""



_HOST = re.compile(r"^(\[[0-9A-Fa-f:.]{2,45}\]|[A-Za-z0-9]([A-Za-z0-9.-]{0,251}[A-Za-z0-9])?)$")
_SCHEMES = {"tls": "tls:// needs the certificates of a secured cluster, which tiltgain "
                   "does not take",
            "inproc": "inproc:// reaches a scheduler inside this process only",
            "ucx": "ucx:// needs UCX, which tiltgain does not install",
            "ws": "ws:// needs a websocket cluster", "wss": "wss:// needs a websocket cluster"}


def scheduler_address(text: str) -> str:
    """A ``--scheduler`` value checked and written out: ``tcp://HOST:PORT``.

    ``HOST:PORT`` without a scheme means tcp. HOST is a name, an IPv4 address or an IPv6
    address in brackets; PORT is 1 to 65535.

    Raises
    ------
    EnvironmentSetupError
        Naming ``--scheduler`` and what is wrong (exit 2): an unknown or unsupported scheme,
        no port, a malformed host or port.
    """
    def printable(t: str, n: int) -> str:
        return "".join(ch if ch.isprintable() else "?" for ch in t[:n])

    where = f"--scheduler {printable(str(text), 80)}"
    usage = "expected tcp://HOST:PORT, e.g. tcp://10.0.0.5:8786"
    raw = str(text).strip()
    scheme, sep, rest = raw.partition("://")
    if not sep:
        scheme, rest = "tcp", raw
    scheme = scheme.lower()
    if scheme in _SCHEMES:
        raise EnvironmentSetupError(f"{where}: {_SCHEMES[scheme]}; {usage}")
    if scheme != "tcp":
        raise EnvironmentSetupError(f"{where}: unknown scheme '{printable(scheme, 20)}://'; "
                                    f"{usage}")
    host, colon, port = rest.rpartition(":")
    if not colon or not host:
        raise EnvironmentSetupError(f"{where}: needs a host and a port; {usage}")
    if not re.fullmatch(r"[0-9]{1,5}", port) or not 1 <= int(port) <= 65535:
        raise EnvironmentSetupError(f"{where}: the port must be a number from 1 to 65535; "
                                    f"{usage}")
    if not _HOST.match(host):
        raise EnvironmentSetupError(f"{where}: '{printable(host, 60)}' is not a host name or "
                                    f"address; {usage}")
    return f"tcp://{host}:{int(port)}"


def _connect(address: str, timeout: float) -> Any:
    """A Dask client of ``address`` that answered within ``timeout`` seconds.

    The connection is made on a daemon thread that is given up after the timeout, so a port
    that accepts and never answers cannot hang the study.
    """
    try:
        from dask.distributed import Client
    except ImportError:
        raise EnvironmentSetupError("--scheduler needs dask.distributed: pip install "
                                    "'tiltgain[dask]'") from None
    box: dict[str, Any] = {}

    def connect() -> None:
        try:
            box["client"] = Client(address, timeout=timeout)
        except BaseException as exc:  # noqa: BLE001 - reported in the caller's thread
            box["error"] = exc

    thread = threading.Thread(target=connect, name="tiltgain-dask-connect", daemon=True)
    thread.start()
    thread.join(timeout + 1.0)
    if thread.is_alive() or not box:
        raise EnvironmentSetupError(f"--scheduler {address}: no answer within {timeout:g} s "
                                    "(is a Dask scheduler listening there? "
                                    "--scheduler-timeout gives it longer)")
    error = box.get("error")
    if isinstance(error, (OSError, TimeoutError)):
        raise EnvironmentSetupError(f"--scheduler {address}: cannot connect "
                                    f"({' '.join(str(error).split())[:160]})")
    if error is not None:
        # what Dask's reader made of a foreign reply (an HTTP server's made it try to
        # allocate 3 EiB) says nothing about the service: only that it is not Dask
        raise EnvironmentSetupError(f"--scheduler {address}: did not answer as a Dask "
                                    "scheduler (its reply is not Dask's protocol; is another "
                                    "service listening on that port?)")
    return box["client"]


# --------------------------------------------------------------------------------------------
# Where chunks run.

MMAP_THRESHOLD = 32 * 2 ** 20
"""glibc's ``M_MMAP_THRESHOLD`` in a worker [bytes]: the model's temporaries (a few MB) come
from the heap instead of fresh pages mapped and unmapped for each (docs/scale.md)."""
TRIM_THRESHOLD = 256 * 2 ** 20
"""glibc's ``M_TRIM_THRESHOLD`` in a worker [bytes]: freed heap memory is kept for the next
chunk instead of being given back to the system after every temporary."""


def tune_allocator() -> bool:
    """Set glibc's allocator thresholds in this (worker) process, as the environment
    variables ``MALLOC_MMAP_THRESHOLD_`` and ``MALLOC_TRIM_THRESHOLD_`` would at its start;
    True when done (False off glibc). Measured in ``benchmarks/bench_study.py``: without
    it a forked worker takes about a tenth of its time in page faults."""
    try:
        import ctypes
        import ctypes.util

        libc = ctypes.CDLL(ctypes.util.find_library("c") or None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        return False
    m_trim_threshold, m_mmap_threshold = -1, -3
    return bool(mallopt(m_mmap_threshold, MMAP_THRESHOLD)) and \
        bool(mallopt(m_trim_threshold, TRIM_THRESHOLD))


def _local_worker_start(parent: int) -> None:
    """Start of a local worker process: the allocator tuned (:func:`tune_allocator`), and a
    watch on the study's process: a worker whose parent is gone (killed with SIGKILL, which
    it cannot pass on) exits within a second instead of waiting for work that never comes."""
    from ..children import exit_with_parent

    tune_allocator()
    exit_with_parent(parent)


ChunkArgs = tuple[StudySpec, tuple[str, ...], np.ndarray, np.ndarray]


class _Backend(Protocol):
    workers: int

    def submit(self, i: int, args: ChunkArgs) -> None: ...

    def next_done(self) -> tuple[int, ChunkResult]: ...

    def close(self, wait: bool = True) -> None: ...


class _InProcess:
    """Chunks run one after the other in this process."""

    workers = 1

    def __init__(self, fn: Callable[..., ChunkResult]):
        self.fn = fn
        self.queue: list[tuple[int, ChunkArgs]] = []

    def submit(self, i: int, args: ChunkArgs) -> None:
        self.queue.append((i, args))

    def next_done(self) -> tuple[int, ChunkResult]:
        i, args = self.queue.pop(0)
        return i, self.fn(*args)

    def close(self, wait: bool = True) -> None:
        self.queue.clear()


class _LocalPool:
    """Chunks on local worker processes; a pool whose process died is started again and
    the chunks in flight are run again (:data:`RESTARTS` times)."""

    def __init__(self, jobs: int, fn: Callable[..., ChunkResult]):
        self.workers = jobs
        self.fn = fn
        self.restarts = 0
        self.pool = self._start()
        self.pending: dict[Future[ChunkResult], tuple[int, ChunkArgs]] = {}

    def _start(self) -> Any:
        import concurrent.futures as cf

        return cf.ProcessPoolExecutor(max_workers=self.workers, initializer=_local_worker_start,
                                      initargs=(os.getpid(),))

    def submit(self, i: int, args: ChunkArgs) -> None:
        self.pending[self.pool.submit(self.fn, *args)] = (i, args)

    def next_done(self) -> tuple[int, ChunkResult]:
        import concurrent.futures as cf
        from concurrent.futures.process import BrokenProcessPool

        while True:
            done, _ = cf.wait(list(self.pending), return_when=cf.FIRST_COMPLETED)
            fut = next(iter(done))
            i, args = self.pending.pop(fut)
            try:
                return i, fut.result()
            except BrokenProcessPool:
                self.restarts += 1
                lost = [(i, args), *self.pending.values()]
                self.pending.clear()
                self.pool.shutdown(wait=False, cancel_futures=True)
                if self.restarts > RESTARTS:
                    first = min(j for j, _ in lost)
                    raise ModelError(f"study: a local worker process died {self.restarts} "
                                     f"times (the last time with chunk {first + 1} in "
                                     "flight; killed by the system, out of memory?); the "
                                     "chunks finished so far are kept in the cache, run "
                                     "the study again to resume") from None
                self.pool = self._start()
                for j, a in sorted(lost, key=lambda x: x[0]):
                    self.submit(j, a)

    def close(self, wait: bool = True) -> None:
        """End the pool: after the last chunk (``wait``), or at once after a failure or an
        interrupt, when the worker processes are terminated (a chunk in flight is lost; the
        finished ones are in the cache)."""
        for fut in self.pending:
            fut.cancel()
        if not wait:
            for proc in list(getattr(self.pool, "_processes", {}).values()):
                proc.terminate()
        self.pool.shutdown(wait=True, cancel_futures=True)


_TUNED: list[bool] = []


def _on_worker(fn: Callable[..., ChunkResult], *args: Any) -> ChunkResult:
    """Run a chunk on a Dask worker, the allocator tuned first (once per worker process,
    also in a worker that replaced a lost one)."""
    if not _TUNED:
        _TUNED.append(tune_allocator())
    return fn(*args)


class _Dask:
    """Chunks on a Dask cluster. Each task carries the study spec (about 8 kB pickled), so a
    task depends on nothing a worker holds: when a worker is lost mid-study, the cluster runs
    its chunks again on the others (or on the worker that replaces it)."""

    def __init__(self, client: Any, spec: StudySpec, fn: Callable[..., ChunkResult]):
        from dask.distributed import wait

        self.client, self.fn, self.wait = client, fn, wait
        self.workers = max(sum(client.nthreads().values()), 1)
        self.pending: dict[Any, int] = {}

    def submit(self, i: int, args: ChunkArgs) -> None:
        fut = self.client.submit(_on_worker, self.fn, *args, pure=False)
        self.pending[fut] = i

    def next_done(self) -> tuple[int, ChunkResult]:
        from dask.distributed import KilledWorker

        try:
            done = self.wait(list(self.pending), return_when="FIRST_COMPLETED").done
        except Exception as exc:  # noqa: BLE001 - cancelled by the cluster, or a lost link
            raise ModelError(f"study: the Dask cluster dropped the chunks in flight "
                             f"({type(exc).__name__}: {' '.join(str(exc).split())[:120]}); "
                             "the chunks finished so far are kept in the cache, run the "
                             "study again to resume") from None
        fut = next(iter(done))
        i = self.pending.pop(fut)
        try:
            return i, fut.result()
        except KilledWorker as exc:
            raise ModelError(f"study: chunk {i + 1} killed the Dask workers that ran it "
                             f"({' '.join(str(exc).split())[:120]}); the chunks finished "
                             "so far are kept in the cache") from None

    def close(self, wait: bool = True) -> None:
        for fut in self.pending:
            fut.cancel()
        self.client.close()
