"""Drawing in a child process, beside the computation that feeds it.

Importing matplotlib takes about 0.4 s, as long as a whole sweep or simulation: a command that
will draw starts a :class:`PlotWorker` first, a child process (forked, so it starts at once)
that imports matplotlib while the parent computes, then draws and writes the figures it is
sent. The figures are drawn by the same functions as in one process, so the files are the same
bytes. Where ``fork`` is not available, or ``TILTGAIN_PLOT_WORKER=0``, :func:`plot_worker`
gives a stand-in that draws in the calling process when :meth:`PlotWorker.finish` is called.

Each job is a module-level function of :mod:`tiltgain.plots` that takes a ``png`` writer
(:func:`~tiltgain.plots.save_figures`, :func:`~tiltgain.plots.save_bode_series`) and its
arguments (data: schedules, Bode data, trajectories), pickled to the child; the jobs share
one :class:`~tiltgain.plots.PngWriter`, so that a file is encoded while the next is drawn.
:meth:`PlotWorker.finish` waits for every file and raises, in the parent, the first error a
job raised. The child ignores Ctrl-C (the parent handles it and ends the child) and ends by
itself when the parent goes away.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from typing import Any

__all__ = ["PlotWorker", "plot_worker"]

Job = tuple[Callable[..., Any], tuple[Any, ...]]


def _warm() -> None:
    """What every figure needs: matplotlib's figure, Agg canvas and PNG writer."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401
    import matplotlib.image  # noqa: F401
    import PIL.PngImagePlugin  # noqa: F401


def _serve(conn: Any) -> None:
    """The child: warm up, then run jobs until ``None``; send back the first error or None."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    error: BaseException | None = None
    try:
        _warm()
    except BaseException as exc:  # reported at the first job
        error = exc
    from ._canvas import PngWriter

    png = PngWriter()
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):   # the parent is gone
            return
        if job is None:
            break
        if error is None:
            func, args = job
            try:
                func(*args, png=png)
            except BaseException as exc:
                error = exc
    try:
        png.close()
    except BaseException as exc:
        error = error or exc
    try:
        conn.send(error)
    except Exception:   # an error that does not pickle: send its text
        conn.send(RuntimeError(f"{type(error).__name__}: {error}"))
    conn.close()


class PlotWorker:
    """A child process that draws what it is sent (see the module docstring).

    Use :func:`plot_worker` to make one.
    """

    def __init__(self) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=_serve, args=(child,), name="tiltgain-plots",
                                    daemon=True)
        self._process.start()
        child.close()
        self._done = False

    def submit(self, func: Callable[..., Any], *args: Any) -> None:
        """Run ``func(*args, png=writer)`` in the child, after the jobs sent before."""
        self._conn.send((func, args))

    def finish(self) -> None:
        """Wait for every job; raise the first error one of them raised."""
        if self._done:
            return
        self._done = True
        try:
            self._conn.send(None)
            error = self._conn.recv()
        except (EOFError, OSError):
            self._process.join()
            raise RuntimeError(f"the drawing process ended unexpectedly (exit code "
                               f"{self._process.exitcode})") from None
        finally:
            self._conn.close()
        self._process.join()
        if error is not None:
            raise error

    def close(self) -> None:
        """End the child without waiting for its jobs (after an error of the parent)."""
        if not self._done:
            self._done = True
            self._conn.close()
            self._process.terminate()
            self._process.join()


class _InProcess:
    """The stand-in where there is no ``fork``: jobs run in this process at :meth:`finish`."""

    def __init__(self) -> None:
        self._jobs: list[Job] = []

    def submit(self, func: Callable[..., Any], *args: Any) -> None:
        self._jobs.append((func, args))

    def finish(self) -> None:
        from ._canvas import PngWriter

        jobs, self._jobs = self._jobs, []
        with PngWriter() as png:
            for func, args in jobs:
                func(*args, png=png)

    def close(self) -> None:
        self._jobs = []


def plot_worker() -> PlotWorker | _InProcess:
    """A :class:`PlotWorker`, started now, or the in-process stand-in (no ``fork``, or
    ``TILTGAIN_PLOT_WORKER=0``)."""
    import multiprocessing

    if (os.environ.get("TILTGAIN_PLOT_WORKER", "1") == "0"
            or "fork" not in multiprocessing.get_all_start_methods()):
        return _InProcess()
    return PlotWorker()
