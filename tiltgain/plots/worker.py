"""Drawing in child processes, beside the computation that feeds them.

Importing matplotlib takes about 0.4 s, as long as a whole sweep or simulation: a command that
will draw starts a :class:`PlotWorker` first, one or two child processes (forked, so they
start at once) that import matplotlib while the parent computes, then draw and write the
figures they are sent, on both cores. The figures are drawn by the same functions as in one
process, so the files are the same bytes. Where ``fork`` is not available, or
``TILTGAIN_PLOT_WORKER=0``, :func:`plot_worker` gives a stand-in that draws in the calling
process when :meth:`PlotWorker.finish` is called.

Each job is a module-level function of :mod:`tiltgain.plots` that takes a ``png`` writer
(:func:`~tiltgain.plots.save_figures`, :func:`~tiltgain.plots.save_bode_series`) and its
arguments (data: schedules, Bode data, trajectories), pickled to the child it is addressed to;
a child's jobs share one :class:`~tiltgain.plots.PngWriter`, so that a file is encoded while
the next is drawn. A job may be sent before its output folder exists (an
:class:`~tiltgain.plots._canvas.InFolder` name: the figure is drawn at once, written into the
folder given to :meth:`PlotWorker.finish`), so that drawing overlaps the computation of the
next figure's data. :meth:`PlotWorker.finish` waits for every file and raises, in the parent,
the first error a job raised. A child ignores Ctrl-C (the parent handles it and ends the
children) and ends by itself when the parent goes away.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from pathlib import Path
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
        if job[0] == "folder":
            png.set_folder(job[1])
            continue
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


class _Child:
    """One forked child and the pipe to it."""

    def __init__(self, ctx: Any, index: int) -> None:
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_serve, args=(child,), name=f"tiltgain-plots-{index}",
                                   daemon=True)
        self.process.start()
        child.close()


class PlotWorker:
    """Child processes that draw what they are sent (see the module docstring).

    Use :func:`plot_worker` to make one.

    Parameters
    ----------
    processes : int
        How many children; a job goes to the one :meth:`submit` names.
    """

    def __init__(self, processes: int = 1) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("fork")
        self._children = [_Child(ctx, k) for k in range(max(1, processes))]
        self._done = False

    @property
    def processes(self) -> int:
        """How many children draw."""
        return len(self._children)

    def submit(self, func: Callable[..., Any], *args: Any, process: int = 0) -> None:
        """Run ``func(*args, png=writer)`` in child ``process`` (modulo their number), after
        the jobs sent to it before."""
        self._children[process % len(self._children)].conn.send((func, args))

    def finish(self, folder: str | Path | None = None) -> None:
        """Wait for every job; raise the first error one of them raised.

        Parameters
        ----------
        folder : path, optional
            Where the jobs' :class:`~tiltgain.plots._canvas.InFolder` names are written.
        """
        if self._done:
            return
        self._done = True
        errors: list[BaseException] = []
        for child in self._children:
            try:
                if folder is not None:
                    child.conn.send(("folder", str(folder)))
                child.conn.send(None)
            except OSError:
                pass
        for child in self._children:
            try:
                error = child.conn.recv()
            except (EOFError, OSError):
                child.process.join()
                error = RuntimeError(f"the drawing process ended unexpectedly (exit code "
                                     f"{child.process.exitcode})")
            finally:
                child.conn.close()
            child.process.join()
            if error is not None:
                errors.append(error)
        if errors:
            raise errors[0]

    def close(self) -> None:
        """End the children without waiting for their jobs (after an error of the parent)."""
        if not self._done:
            self._done = True
            for child in self._children:
                child.conn.close()
                child.process.terminate()
                child.process.join()


class _InProcess:
    """The stand-in where there is no ``fork``: jobs run in this process at :meth:`finish`."""

    processes = 1

    def __init__(self) -> None:
        self._jobs: list[Job] = []

    def submit(self, func: Callable[..., Any], *args: Any, process: int = 0) -> None:
        self._jobs.append((func, args))

    def finish(self, folder: str | Path | None = None) -> None:
        from ._canvas import PngWriter

        jobs, self._jobs = self._jobs, []
        with PngWriter() as png:
            for func, args in jobs:
                func(*args, png=png)
            if folder is not None:
                png.set_folder(folder)

    def close(self) -> None:
        self._jobs = []


def plot_worker(processes: int = 1) -> PlotWorker | _InProcess:
    """A :class:`PlotWorker` of ``processes`` children (at most the cores this process may
    use), started now, or the in-process stand-in (no ``fork``, or
    ``TILTGAIN_PLOT_WORKER=0``)."""
    import multiprocessing

    if (os.environ.get("TILTGAIN_PLOT_WORKER", "1") == "0"
            or "fork" not in multiprocessing.get_all_start_methods()):
        return _InProcess()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return PlotWorker(max(1, min(processes, cores or 1)))

