"""A study written out: every vehicle a study file samples through the sweep, and its checks.

:func:`write_study` is what ``tiltgain study`` runs: the study file read, its vehicles sampled
(:func:`tiltgain.design.sampling.sample`), the chunks run or found finished
(:func:`~.study_executor.run_study`, with the chunk cache in ``OUT/.tiltgain-chunks``), then
study.csv, study.json and the plots published together.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ..design.sampling import Samples, StudySpec
from ..design.study import CHUNK_SIZE, StudyResult
from ..io.staging import check_out, staged_output, write_text
from .progress import ProgressCallback

__all__ = ["StudyRun", "CACHE_FOLDER", "write_study"]

CACHE_FOLDER = ".tiltgain-chunks"
"""The folder of finished chunks inside the output folder."""


@dataclass(frozen=True)
class StudyRun:
    """What :func:`write_study` did.

    Attributes
    ----------
    spec : StudySpec
    samples : Samples
    result : StudyResult
    chunks : int
        Chunks of the study.
    found : int
        Chunks found finished in the cache (not run again).
    out : Path
    written : tuple of str
    """

    spec: StudySpec
    samples: Samples
    result: StudyResult
    chunks: int
    found: int
    out: Path
    written: tuple[str, ...]

    @property
    def unstable(self) -> int:
        """Vehicles whose linear model is unstable at some speed (no gain there)."""
        import numpy as np

        return int(np.any(self.result.status == "unstable", axis=1).sum())


def write_study(study: str | Path, out: str | Path, *, jobs: int | None = None,
                scheduler: str | None = None, chunk_size: int = CHUNK_SIZE,
                plots: bool = True, progress: ProgressCallback | None = None,
                report: bool = False) -> StudyRun:
    """Run the study of ``study`` and write its results table into ``out``.

    Parameters
    ----------
    study : str or Path
        The study file.
    out : str or Path
        The output folder (checked first, replaced as a whole); the finished chunks are kept
        in its :data:`CACHE_FOLDER` so that an interrupted study resumes.
    jobs : int, optional
        Local worker processes (default: all cores).
    scheduler : str, optional
        A Dask scheduler's address (``tcp://HOST:PORT``).
    chunk_size : int
        Vehicles per chunk.
    plots : bool
        Write study.png (gain bands) and, with checks, checks.png too.
    progress : callable, optional
        Called as ``progress(done, total, "chunks")``.
    report : bool
        Also write report.html and report.md (:mod:`tiltgain.workflows.report`).
    """
    from ..design.sampling import sample
    from ..io.inputs.study_file import load_study
    from ..io.reports.study_tables import study_csv, study_json
    from .study_executor import run_study

    out = check_out(out)
    spec = load_study(study)
    samples = sample(spec)
    chunks = -(-samples.size // chunk_size)
    result, found = run_study(spec, samples, jobs=jobs, scheduler=scheduler,
                              chunk_size=chunk_size, cache=out / CACHE_FOLDER,
                              progress=progress)
    names = ["study.csv", "study.json"]
    with staged_output(out) as stage:
        write_text(stage / names[0], study_csv(result, spec.base))
        write_text(stage / names[1], study_json(result, spec.base))
        if plots:
            from ..plots import save, study_figure

            save(study_figure(*_stable_for_plot(result, f"{spec.name}: {samples.size} "
                                                        f"vehicles ({spec.method})")),
                 stage / "study.png")
            names.append("study.png")
            if result.checks:
                from ..plots import checks_figure

                save(checks_figure(result), stage / "checks.png")
                names.append("checks.png")
        if report:
            from .report import report_files

            for name, text in report_files(stage):
                write_text(stage / name, text)
                names.append(name)
    return StudyRun(spec, samples, result, chunks, found, out, tuple(names))


def _stable_for_plot(result: StudyResult, title: str) -> tuple[StudyResult, str]:
    """The result with only the vehicles stable at every speed in its gains (for the gain
    bands; the ok share still counts every vehicle), and the title saying how many were left
    out. Unchanged when none is unstable."""
    import numpy as np

    stable = ~np.any(result.status == "unstable", axis=1)
    if stable.all():
        return result, title
    left = int((~stable).sum())
    return (dataclasses.replace(result, K_dtheta=result.K_dtheta[stable]),
            f"{title}; {left} unstable left out of the gain bands")
