"""``tiltgain study``: every vehicle a study file samples through the sweep, in parallel."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from .options import NoPlotsOpt, QuietOpt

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
        "where it stopped. A progress bar shows on a terminal.\n\nExit codes: 0 done; 2 bad "
        "input; 3 model failure.")

StudyArg = Annotated[Path, typer.Argument(
    metavar="STUDY.yaml", help="Study file, e.g. configs/studies/clever-spread.yaml.",
    show_default=False)]


def command(
    study: StudyArg,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created if "
                                      "needed; files in it are replaced).")] = Path(
        "tiltgain-study"),
    jobs: Annotated[Optional[int], typer.Option(
        "--jobs", "-j", metavar="N", min=1,
        help="Local worker processes. [default: all cores]")] = None,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", metavar="tcp://HOST:PORT",
        help="Run the chunks on this Dask scheduler (needs pip install 'tiltgain[dask]').",
        show_default=False)] = None,
    chunk_size: Annotated[int, typer.Option(
        "--chunk-size", metavar="N", min=1, help="Vehicles per chunk.")] = 250,
    no_plots: NoPlotsOpt = False,
    quiet: QuietOpt = False,
) -> None:
    """Run the study and write its results table."""
    from ..design.sampling import sample
    from ..io.scale_tables import study_csv, study_json
    from ..io.staging import staged_output, write_text
    from ..io.study_file import load_study
    from ..io.study_run import Progress, run_study
    from ..units import ms_to_kmh

    spec = load_study(study)
    samples = sample(spec)
    chunks = -(-samples.size // chunk_size)
    progress = Progress(chunks, enabled=None if not quiet else False)
    try:
        result, found = run_study(spec, samples, jobs=jobs, scheduler=scheduler,
                                  chunk_size=chunk_size, cache=out / ".tiltgain-chunks",
                                  on_chunk=progress.step)
    finally:
        progress.close()
    names = ["study.csv", "study.json"]
    with staged_output(out) as stage:
        write_text(stage / names[0], study_csv(result, spec.base))
        write_text(stage / names[1], study_json(result, spec.base))
        if not no_plots:
            from ..plots import save, study_figure

            save(study_figure(*_stable_for_plot(result, f"{spec.name}: {samples.size} "
                                                        f"vehicles ({spec.method})")),
                 stage / "study.png")
            names.append("study.png")
            if result.checks:
                from ..plots import checks_figure

                save(checks_figure(result), stage / "checks.png")
                names.append("checks.png")
    if quiet:
        return
    import numpy as np

    typer.echo(f"{spec.name}: {samples.size} vehicles ({spec.method}), {chunks} chunks"
               + (f", {found} found finished" if found else ""))
    typer.echo(f"{'speed':>7}  {'ok':>6}  {'K_dtheta: min':>13} {'median':>8} {'max':>8}")
    for j, v in enumerate(result.speeds):
        # an unstable vehicle has no gain: left out of min/median/max, and counted
        stable = result.status[:, j] != "unstable"
        k = result.K_dtheta[stable, j]
        ok = float(np.mean(result.status[:, j] == "ok"))
        left = int((~stable).sum())
        note = f"  ({left} unstable left out)" if left else ""
        if k.size:
            typer.echo(f"{ms_to_kmh(v):>7g}  {100 * ok:>5.1f}%  {k.min():>13.4f} "
                       f"{np.median(k):>8.4f} {k.max():>8.4f}{note}")
        else:
            typer.echo(f"{ms_to_kmh(v):>7g}  {100 * ok:>5.1f}%  {'-':>13} {'-':>8} "
                       f"{'-':>8}{note}")
    for c, label in enumerate(result.checks):
        assert result.metrics is not None
        m = result.metrics[:, c]
        ran = m[:, 3] >= 0
        typer.echo(f"check {label}: {100 * float(np.mean(m[ran, 3])) if ran.any() else 0:.1f}% "
                   f"lift a wheel, {100 * float(np.mean(m[ran, 4])) if ran.any() else 0:.1f}% "
                   f"roll over, peak ay {np.median(m[ran, 0]) if ran.any() else 0:.2f} m/s^2 "
                   f"(median)" + (f"; {int((~ran).sum())} runs failed" if (~ran).any() else ""))
    unstable = int(np.any(result.status == "unstable", axis=1).sum())
    if unstable:
        typer.echo(f"note: {unstable} of {samples.size} vehicles are unstable at some speed: "
                   "their gain, excess and ratio cells are empty in study.csv, and they are "
                   "left out of the statistics above"
                   + ("" if no_plots else " and of the gain bands of study.png"), err=True)
    typer.echo(f"wrote {', '.join(str(out / n) for n in names)}")


def _stable_for_plot(result: Any, title: str) -> tuple[Any, str]:
    """The result with only the vehicles stable at every speed in its gains (for the gain
    bands; the ok share still counts every vehicle), and the title saying how many were left
    out. Unchanged when none is unstable."""
    import dataclasses

    import numpy as np

    stable = ~np.any(result.status == "unstable", axis=1)
    if stable.all():
        return result, title
    left = int((~stable).sum())
    return (dataclasses.replace(result, K_dtheta=result.K_dtheta[stable]),
            f"{title}; {left} unstable left out of the gain bands")
