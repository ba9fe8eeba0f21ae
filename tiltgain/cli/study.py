"""``tiltgain study``: every vehicle a study file samples through the sweep, in parallel."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .options import NoPlotsOpt, OutOpt, QuietOpt, ReportPageOpt
from .progress import Progress
from .report import study_table

HELP = ("Run every vehicle of a study file through the sweep (the batched exact solver) and, "
        "where the study lists checks, through non-linear manoeuvres; write one results "
        "table: study.csv and study.json (the sampled parameters, then per speed the gain, "
        "status, excess over the criterion and load-transfer ratio, then the metrics of each "
        "check), and unless --no-plots study.png (gain bands against speed) and checks.png "
        "(metric distributions). A vehicle whose linear model is unstable at a speed has "
        "status unstable there, empty cells, and is left out of the statistics and the "
        "gain bands (the count is printed).\n\nThe work is cut into "
        "chunks that run on all local cores (--jobs) or on a Dask cluster (--scheduler). "
        "Finished chunks are kept in OUT/.tiltgain-chunks, so an interrupted study resumes "
        "where it stopped. Progress is shown on stderr on a terminal (not when CI is set)."
        "\n\nExit codes: 0 done; 2 bad input; 3 model failure.")

StudyArg = Annotated[Path, typer.Argument(
    metavar="STUDY.yaml", help="Study file, e.g. configs/studies/clever-spread.yaml.",
    show_default=False)]
JobsOpt = Annotated[Optional[int], typer.Option(
    "--jobs", "-j", metavar="N", min=1, help="Local worker processes. [default: all cores]")]
SchedulerOpt = Annotated[Optional[str], typer.Option(
    "--scheduler", metavar="tcp://HOST:PORT",
    help="Run the chunks on this Dask scheduler (needs pip install 'tiltgain[dask]').",
    show_default=False)]
ChunkSizeOpt = Annotated[int, typer.Option("--chunk-size", metavar="N", min=1,
                                           help="Vehicles per chunk.")]


def command(
    study: StudyArg,
    out: OutOpt = Path("tiltgain-study"),
    jobs: JobsOpt = None,
    scheduler: SchedulerOpt = None,
    chunk_size: ChunkSizeOpt = 250,
    no_plots: NoPlotsOpt = False,
    report: ReportPageOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Run the study and write its results table."""
    from ..workflows.study import write_study

    with Progress(enabled=None if not quiet else False) as progress:
        run = write_study(study, out, jobs=jobs, scheduler=scheduler, chunk_size=chunk_size,
                          plots=not no_plots, progress=progress, report=report)
    if quiet:
        return
    typer.echo(study_table(run))
    if run.unstable:
        typer.echo(f"note: {run.unstable} of {run.samples.size} vehicles are unstable at some "
                   "speed: their gain, excess and ratio cells are empty in study.csv, and they "
                   "are left out of the statistics above"
                   + ("" if no_plots else " and of the gain bands of study.png"), err=True)
    typer.echo(f"wrote {', '.join(str(run.out / n) for n in run.written)}")
