"""``tiltgain study``: every vehicle a study file samples through the sweep, in parallel."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .options import PATH, EngineOpt, NoPlotsOpt, OutOpt, QuietOpt, ReportPageOpt, time_limit
from .progress import Progress
from .report import study_table

HELP = ("Run every vehicle of a study file through the sweep (the batched exact solver) and, "
        "where the study lists checks, through non-linear manoeuvres; write one results "
        "table: study.csv with its sidecar study.meta.json, and study.json (per vehicle the "
        "sampled parameters, per speed the gain, status, excess over the criterion and "
        "load-transfer ratio, the metrics of each check), and unless --no-plots study.png "
        "(gain bands against speed) and checks.png (metric distributions). A sampled vehicle "
        "that fails a cross-check of the vehicle file (a + b = L, m_c < m, ...) is not a "
        "vehicle: its rows have status inconsistent and no values. A vehicle whose linear "
        "model is unstable at a speed has status unstable there and empty cells; both are "
        "left out of the statistics and the gain bands (the counts are printed).\n\n"
        "The work is cut into chunks that run on all local cores (--jobs) or on a Dask "
        "cluster (--scheduler), and the tables are written as the chunks finish. Finished "
        "chunks are kept in a cache outside the output folder (.OUT.tiltgain-cache next to "
        "it, or --cache DIR), so an interrupted study resumes where it stopped and an "
        "unchanged rerun only writes the tables; delete the folder to recompute. A chunk in "
        "which a check run was stopped at the wall-clock limit (TILTGAIN_TIME_LIMIT, 300 s "
        "by default) is not kept: a rerun computes it. Progress is shown on stderr on a "
        "terminal (not when CI is set).\n\nExit codes: 0 done (also when some vehicles fail "
        "a cross-check or some check runs fail: the notes count them); 2 bad input (a file, "
        "an option, the output or cache folder, an unreachable scheduler, a study none of "
        "whose samples is a vehicle); 3 a model failure (a check none of whose runs "
        "finished) or workers that kept dying; nothing is written with 2 or 3.")

StudyArg = Annotated[Path, typer.Argument(
    metavar="STUDY.yaml", help="Study file, e.g. configs/studies/clever-spread.yaml.",
    show_default=False, click_type=PATH)]
JobsOpt = Annotated[Optional[int], typer.Option(
    "--jobs", "-j", metavar="N", min=1, max=1024,
    help="Local worker processes. [default: all cores]")]
SchedulerOpt = Annotated[Optional[str], typer.Option(
    "--scheduler", metavar="tcp://HOST:PORT",
    help="Run the chunks on this Dask scheduler (needs pip install 'tiltgain[dask]'; start "
         "its workers as docs/scale.md says, for full speed).", show_default=False)]
SchedulerTimeoutOpt = Annotated[float, typer.Option(
    "--scheduler-timeout", metavar="SECONDS", min=0.1, max=3600,
    help="How long the scheduler has to answer.")]
ChunkSizeOpt = Annotated[int, typer.Option("--chunk-size", metavar="N", min=1, max=100_000,
                                           help="Vehicles per chunk.")]
CacheOpt = Annotated[Optional[Path], typer.Option(
    "--cache", metavar="DIR",
    help="Folder of finished chunks (created; a folder that exists must be empty or a "
         "tiltgain cache). [default: .OUT.tiltgain-cache next to --out]", show_default=False,
    click_type=PATH)]
NoCacheOpt = Annotated[bool, typer.Option(
    "--no-cache", help="Keep no finished chunks (an interrupted study starts again).")]


def command(
    study: StudyArg,
    out: OutOpt = Path("tiltgain-study"),
    jobs: JobsOpt = None,
    scheduler: SchedulerOpt = None,
    scheduler_timeout: SchedulerTimeoutOpt = 10.0,
    chunk_size: ChunkSizeOpt = 250,
    cache: CacheOpt = None,
    no_cache: NoCacheOpt = False,
    no_plots: NoPlotsOpt = False,
    report: ReportPageOpt = False,
    quiet: QuietOpt = False,
    engine: EngineOpt = "auto",
) -> None:
    """Run the study and write its results table."""
    from ..workflows.study import write_study

    with Progress(enabled=None if not quiet else False) as progress:
        run = write_study(study, out, jobs=jobs, scheduler=scheduler,
                          scheduler_timeout=scheduler_timeout, chunk_size=chunk_size,
                          cache=cache, use_cache=not no_cache, plots=not no_plots,
                          progress=progress, report=report, time_limit=time_limit(),
                          engine=engine)
    for note in run.notes:
        typer.echo(f"note: {note}", err=True)
    if quiet:
        return
    typer.echo(study_table(run))
    n = run.summary.vehicles
    if run.inconsistent:
        which = ", ".join(f"{name} {count}" for name, count in
                          sorted(run.summary.inconsistent.items()))
        typer.echo(f"note: {run.inconsistent} of {n} sampled vehicles fail a cross-check of "
                   f"the vehicle file ({which}): they are not vehicles, their rows have "
                   "status inconsistent and no values, and they are left out of the "
                   "statistics above", err=True)
    if run.unstable:
        typer.echo(f"note: {run.unstable} of {n} vehicles are unstable at some "
                   "speed: their gain, excess and ratio cells are empty in study.csv, and they "
                   "are left out of the statistics above"
                   + ("" if no_plots else " and of the gain bands of study.png"), err=True)
    typer.echo(f"wrote {', '.join(str(run.out / n) for n in run.written)}")
    if run.cache is not None:
        typer.echo(f"chunk cache: {run.cache} (kept for reruns; delete it to recompute)")
