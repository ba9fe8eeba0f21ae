"""A study written out: every vehicle a study file samples through the sweep, and its checks.

:func:`write_study` is what ``tiltgain study`` runs. Before any work: the output folder is
checked, the ``--scheduler`` address too (and the scheduler must answer), the study file is
read, and the chunk cache (outside the output folder: ``.OUT.tiltgain-cache`` next to it, or
``--cache``) is opened and locked. Then the vehicles are sampled, run (or found in the cache)
and written chunk by chunk, in sample order, straight into the staging folder: study.csv and
study.json grow as the chunks finish, and nothing holds the whole table. Last come
study.meta.json (the provenance and the summary), the plots, and the publish step. The cache
is kept: an unchanged rerun finds every chunk.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..design.sampling import STUDY_STATUS, StudySpec, sample_checks
from ..design.study import CHUNK_SIZE, StudyResult
from ..io.reports.study_tables import StudySummary, StudyTables
from ..io.staging import check_out, staged_output, write_text
from ..io.staging.chunk_cache import ChunkCache, default_cache
from ..io.staging.output_folder import out_error
from .progress import ProgressCallback
from .study_backends import SCHEDULER_TIMEOUT, scheduler_address
from .study_executor import StudyRunner

if TYPE_CHECKING:
    from ..plots.worker import InProcessPlotter, PlotWorker

__all__ = ["StudyRun", "write_study", "no_answer", "PLOT_VEHICLES"]

PLOT_VEHICLES = 100_000
"""Most vehicles study.png and checks.png are drawn from: a larger study is drawn from every
k-th vehicle (k = ceil(N / PLOT_VEHICLES), said in the title); the tables and the summary
always cover every vehicle."""


@dataclass(frozen=True)
class StudyRun:
    """What :func:`write_study` did.

    Attributes
    ----------
    spec : StudySpec
    summary : StudySummary
        Per speed the statuses and the spread of the gain, per check its outcome, and the
        vehicles that are not vehicles (a failed cross-check).
    chunks : int
        Chunks of the study.
    found : int
        Chunks found finished in the cache (not run again).
    cache : Path or None
        The cache folder (kept; delete it to recompute).
    notes : tuple of str
        What was mended on the way (a damaged chunk in the cache, run again).
    out : Path
    written : tuple of str
    """

    spec: StudySpec
    summary: StudySummary
    chunks: int
    found: int
    cache: Path | None
    notes: tuple[str, ...]
    out: Path
    written: tuple[str, ...]

    @property
    def unstable(self) -> int:
        """Vehicles whose linear model is unstable at some speed (no gain there)."""
        return self.summary.unstable

    @property
    def inconsistent(self) -> int:
        """Sampled vehicles that fail a cross-check of the vehicle file (no gains at all)."""
        return sum(self.summary.inconsistent.values())


def write_study(study: str | Path, out: str | Path, *, jobs: int | None = None,
                scheduler: str | None = None,
                scheduler_timeout: float = SCHEDULER_TIMEOUT,
                chunk_size: int = CHUNK_SIZE, cache: str | Path | None = None,
                use_cache: bool = True, plots: bool = True,
                progress: ProgressCallback | None = None,
                report: bool = False, time_limit: float | None = None,
                engine: str = "auto") -> StudyRun:
    """Run the study of ``study`` and write its results tables into ``out``.

    Parameters
    ----------
    study : str or Path
        The study file.
    out : str or Path
        The output folder (checked first, replaced as a whole).
    jobs : int, optional
        Local worker processes (default: all cores).
    scheduler : str, optional
        A Dask scheduler's address (``tcp://HOST:PORT``).
    scheduler_timeout : float
        Seconds the scheduler has to answer.
    chunk_size : int
        Vehicles per chunk.
    cache : str or Path, optional
        The folder of finished chunks (default ``.OUT.tiltgain-cache`` next to ``out``).
    use_cache : bool
        False: keep no chunks (nothing resumes).
    plots : bool
        Write study.png (gain bands) and, with checks, checks.png too.
    progress : callable, optional
        Called as ``progress(done, total, "chunks")``.
    report : bool
        Also write report.html and report.md (:mod:`tiltgain.workflows.report`).
    time_limit : float, optional
        Wall-clock limit of each check's integration [s] (``TILTGAIN_TIME_LIMIT``); a run
        that reaches it has empty cells, and its chunk is not kept in the cache (the limit
        and the machine's load are not properties of the vehicle: a rerun computes it).
    engine : {"auto", "python", "compiled"}
        The integrator of the checks (:func:`~tiltgain.nonlinear.engine.choose_engine` for
        every check of every vehicle); the results are the same, bit for bit.

    Raises
    ------
    TiltgainError
        ConfigError or OutputError or EnvironmentSetupError (bad input: nothing is run or
        written; also a study none of whose samples is a vehicle, :func:`no_answer`),
        ModelError (a failure naming the computation, or a check none of whose runs
        finished; nothing is written, the finished chunks are kept).
    """
    from ..errors import ConfigError
    from ..io.inputs.study_file import load_study, study_files

    for option, value, top in (("--jobs", jobs, 1024), ("--chunk-size", chunk_size, 100_000)):
        if value is not None and not 1 <= value <= top:
            raise ConfigError(option, "", f"must be 1-{top}, got {value}")
    spec = load_study(study)
    out = check_out(out, reads=study_files(spec, "STUDY.yaml"))
    address = scheduler_address(scheduler) if scheduler is not None else None
    if not scheduler_timeout > 0:
        from ..errors import EnvironmentSetupError

        raise EnvironmentSetupError(f"--scheduler-timeout: must be a number of seconds > 0, "
                                    f"got {scheduler_timeout:g}")
    import dataclasses

    from ..nonlinear.engine import choose_engine

    chosen = choose_engine(engine, spec.size * len(spec.checks), "--engine")
    spec = dataclasses.replace(spec, engine=chosen)
    if time_limit is not None:
        spec = dataclasses.replace(spec, time_limit=float(time_limit))
    store = None
    if use_cache:
        folder = Path(cache) if cache is not None else default_cache(out)
        _check_cache_place(folder, out)
        store = ChunkCache(folder, "--cache" if cache is not None else "the chunk cache")
        store.open()
    plotter = None
    try:
        if plots:       # a child that imports matplotlib while the chunks run, then draws
            from ..plots.worker import plot_worker

            plotter = plot_worker(1)
        runner = StudyRunner(spec, jobs=jobs, scheduler=address,
                             scheduler_timeout=scheduler_timeout, chunk_size=chunk_size,
                             cache=store, progress=progress)
        names = ["study.csv", "study.meta.json", "study.json"]
        with staged_output(out, None if plotter is None else plotter.close) as stage:
            tables, summary = _write_tables(spec, runner, stage)
            if plotter is not None:
                names += _plots(spec, tables, stage, plotter)
            if report:
                from .report import report_files

                for name, text in report_files(stage):
                    write_text(stage / name, text)
                    names.append(name)
    finally:
        if plotter is not None:
            plotter.close()
        if store is not None:
            store.close()
    return StudyRun(spec, summary, runner.chunks, runner.found,
                    store.folder if store is not None else None, tuple(runner.notes), out,
                    tuple(names))


def _check_cache_place(folder: Path, out: Path) -> None:
    """The cache may not be the output folder, inside it, or hold it."""
    import os

    cache, target = Path(os.path.abspath(folder)), Path(os.path.abspath(out))
    if cache == target or target in cache.parents or cache in target.parents:
        raise out_error(out, f"and the chunk cache {folder} may not be inside one another "
                             "(the output folder is replaced as a whole)")


def _write_tables(spec: StudySpec, runner: StudyRunner,
                  stage: Path) -> tuple[StudyTables, StudySummary]:
    with open(stage / "study.csv", "w", encoding="utf-8", newline="\n") as csv, \
            open(stage / "study.json", "w", encoding="utf-8", newline="\n") as doc:
        tables = StudyTables(spec, runner.size, csv, doc)
        for samples, result in runner:
            tables.write(samples, result, sample_checks(spec, samples))
        summary = tables.finish()
    no_answer(spec, summary)
    write_text(stage / "study.meta.json", tables.meta(summary))
    return tables, summary


def no_answer(spec: StudySpec, summary: StudySummary) -> None:
    """Refuse a study that computed nothing of what it was asked (nothing is written).

    Raises
    ------
    ConfigError
        When every sampled vehicle fails a cross-check of the vehicle file (exit 2, naming
        the study file and the check): no sample is a vehicle, so the study file is at fault
        (it samples keys a check ties together apart, or out of the check's range).
    ModelError
        When a check has runs and not one finished (exit 3, naming the check): the model or
        its solver failed on every vehicle, or the wall-clock limit stopped every run. A check
        some of whose runs finished is a result (exit 0; the failed runs are counted).
    """
    from ..errors import ConfigError, ModelError
    from ..vehicle_checks import CROSS_CHECKS

    n = summary.vehicles
    if n and sum(summary.inconsistent.values()) == n:
        names = {c.name: c for c in CROSS_CHECKS}
        parts = []
        for name, count in sorted(summary.inconsistent.items()):
            reads = names[name].reads
            sampled = [k for k in reads if k in spec.parameters]
            parts.append(f"{name} ({count}; it reads {', '.join(reads)}"
                         + (f", of which the study samples {', '.join(sampled)}"
                            if sampled else "") + ")")
        raise ConfigError(spec.source, "parameters",
                          f"every one of the {n} sampled vehicles fails a cross-check of the "
                          f"vehicle file: {'; '.join(parts)}; no sample is a vehicle, so "
                          "nothing was computed (sample the keys a check ties together "
                          "jointly, or narrow their ranges)")
    for check in summary.checks:
        if check.ran == 0 and check.failed > 0:
            why = (f"{check.timed_out} stopped at the wall-clock limit, TILTGAIN_TIME_LIMIT "
                   "or 300 s by default, and are not kept in the cache"
                   if check.timed_out == check.failed else
                   "the non-linear model or its solver failed"
                   + (f", {check.timed_out} stopped at the wall-clock limit"
                      if check.timed_out else "")
                   + "; `tiltgain simulate` of one sampled vehicle shows why")
            raise ModelError(f"study {spec.source}: check {check.label}: none of its "
                             f"{check.failed} runs finished ({why}); nothing was written")


def _plots(spec: StudySpec, tables: StudyTables, stage: Path,
           plotter: PlotWorker | InProcessPlotter) -> list[str]:
    """study.png and (with checks) checks.png, drawn by ``plotter`` from at most
    :data:`PLOT_VEHICLES` vehicles (every k-th of a larger study); waits for the files."""
    from ..plots import checks_figure, save_figures, study_figure

    n = tables.vehicles
    step = max(-(-n // PLOT_VEHICLES), 1)
    pick = np.arange(0, n, step)
    codes = tables.codes[pick]
    no_gain = [STUDY_STATUS.index("unstable"), STUDY_STATUS.index("inconsistent")]
    with_gain = ~np.any(np.isin(codes, no_gain), axis=1)
    # the figure reads only which rows are ok: two characters a cell, not the longest name
    status = np.where(codes == STUDY_STATUS.index("ok"), "ok", "no")
    title = f"{spec.name}: {n} vehicles ({spec.method})"
    if step > 1:
        title += f"; drawn from every {step}th"
    left = int((~with_gain).sum())
    if left:
        title += f"; {left} without a gain at some speed left out of the gain bands"
    speeds = np.asarray(spec.base.sweep.speeds_ms, dtype=float)
    result = StudyResult(name=spec.name, digest=spec.digest(), method=spec.method,
                         keys=tuple(spec.parameters), values=np.zeros((0, 0)), variants=(),
                         digests=(), speeds=speeds, K_dtheta=tables.gains[pick][with_gain],
                         status=status, excess_db=np.zeros((0, 0)),
                         dfz_ratio=np.zeros((0, 0)),
                         checks=tuple(c.label for c in spec.checks),
                         metrics=tables.metrics[pick])
    specs: list[tuple[Any, tuple[Any, ...], Path, None]] = [
        (_quiet_study_figure if not with_gain.any() else study_figure, (result, title),
         stage / "study.png", None)]
    names = ["study.png"]
    if spec.checks:
        ran = tables.failed[pick] < 0
        specs.append((checks_figure, (dataclasses.replace(result,
                                                          metrics=tables.metrics[pick][ran]),),
                      stage / "checks.png", None))
        names.append("checks.png")
    plotter.submit(save_figures, specs)
    plotter.finish()
    return names


def _quiet_study_figure(result: StudyResult, title: str) -> Any:
    """study_figure of a study in which no vehicle has a gain: no band, so nothing for the
    legend (matplotlib's warning about that is not shown)."""
    import warnings

    from ..plots import study_figure

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "No artists with labels", UserWarning)
        return study_figure(result, title)
