"""A base vehicle file against its variants, written out: ``tiltgain compare``.

:func:`write_comparison` validates every file first, sweeps each with the same design
options, sets the schedules side by side (:func:`tiltgain.design.variants.compare_schedules`)
and publishes compare.md, compare.csv, compare.json and two overlay plots together.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..config import Override
from ..design.variants import VariantComparison
from ..errors import ModelError
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from .arguments import check_files_given
from .progress import ProgressCallback

__all__ = ["ComparisonRun", "PLOT_NAMES", "labels_for", "write_comparison"]

PLOT_NAMES = ("compare_k_dtheta.png", "compare_dfz.png")
"""The plots of ``tiltgain compare``: Kδθ and peak |ΔFz/ayd| against speed, one line per
file."""


@dataclass(frozen=True)
class ComparisonRun:
    """What :func:`write_comparison` did: the comparison, its Markdown (compare.md), the
    output folder and the names of the files written."""

    comparison: VariantComparison
    markdown: str
    out: Path
    written: tuple[str, ...]


def labels_for(paths: Sequence[Path]) -> list[str]:
    """A short name per file, one of its own: its stem, or the path as given where stems
    repeat, and ``_2``, ``_3``, ... after a label that still repeats (a file given twice); as a
    CSV cell (:func:`~tiltgain.io.formats.text.csv_label`: ``my vehicle,2`` ->
    ``my_vehicle_2``), so that compare.csv reads alike in every CSV reader."""
    from ..io.formats.text import csv_label

    stems = [csv_label(p.stem) for p in paths]
    labels = [s if stems.count(s) == 1 else csv_label(str(p))
              for s, p in zip(stems, paths, strict=True)]
    out: list[str] = []
    for label in labels:
        unique, n = label, 1
        while unique in out or (n > 1 and unique in labels):
            n += 1
            unique = f"{label}_{n}"
        out.append(unique)
    return out


def write_comparison(base: str | Path, variants: Sequence[str | Path], out: str | Path, *,
                     overrides: Sequence[Override] = (), plots: bool = True,
                     progress: ProgressCallback | None = None,
                     report: bool = False) -> ComparisonRun:
    """Sweep ``base`` and each of ``variants`` and write the comparison into ``out``.

    Parameters
    ----------
    base : str or Path
        The base vehicle file.
    variants : sequence of str or Path
        The variant vehicle files (any files, usually ``extends: base``): at least one (one
        path, a str or a Path, is one file).
    out : str or Path
        The output folder (checked first, replaced as a whole).
    overrides : sequence of Override
        Applied to every file.
    plots : bool
        Write the two overlay plots too.
    progress : callable, optional
        Called as ``progress(i, n, "sweeping <label>")`` before each sweep.
    report : bool
        Also write report.html and report.md (:mod:`tiltgain.workflows.report`), made from
        compare.json and the plots as published.
    """
    from ..design.sweep import sweep
    from ..design.variants import compare_schedules
    from ..io.reports import variants_report as writers

    variants = check_files_given(variants, "variants", "variant vehicle file")
    paths = [Path(base), *(Path(v) for v in variants)]
    configs = [load_config(p, overrides) for p in paths]
    out = check_out(out, reads=(*configs[0].files("BASE"),
                                *(f for c in configs[1:] for f in c.files("VARIANT"))))
    labels = labels_for(paths)
    schedules = []
    for i, (path, label, cfg) in enumerate(zip(paths, labels, configs, strict=True), start=1):
        if progress:
            progress(i, len(configs), f"sweeping {label}")
        try:
            schedules.append(sweep(cfg))
        except ModelError as exc:   # name the file of the several whose model failed
            if str(exc).startswith(str(path)):
                raise
            raise type(exc)(f"{path}: {exc}") from None
    comparison = compare_schedules(schedules[0], schedules[1:], labels)
    markdown = writers.variants_markdown(comparison)
    texts = {"md": markdown, "csv": writers.variants_csv(comparison),
             "meta": writers.variants_meta_json(comparison),
             "json": writers.variants_json(comparison)}
    written = []
    with staged_output(out) as stage:
        for kind, text in texts.items():
            write_text(stage / writers.FILE_NAMES[kind], text)
            written.append(writers.FILE_NAMES[kind])
        if plots:
            from ..plots import save, variants_dfz_figure, variants_gain_figure

            save(variants_gain_figure(comparison), stage / PLOT_NAMES[0])
            save(variants_dfz_figure(comparison), stage / PLOT_NAMES[1])
            written += PLOT_NAMES
        if report:
            from .report import report_files

            for name, text in report_files(stage):
                write_text(stage / name, text)
                written.append(name)
    return ComparisonRun(comparison, markdown, out, tuple(written))
