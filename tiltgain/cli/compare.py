"""``tiltgain compare``: a base vehicle file against its variants, side by side."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from .options import DESIGN, NoPlotsOpt, QuietOpt, load, with_overrides
from .report import files_written

HELP = ("Compare a base vehicle file with one or more variants: the parameters that differ "
        "(only those, with the change in %), and at each speed the steering gain Kδθ and its "
        "status, the peak load transfer |ΔFz/ayd| and the ay rise of every file with the "
        "difference from the base, and which file is the worst.\n\nWrites compare.md (ready "
        "to paste into a pull request), compare.csv, compare.json and, unless --no-plots, "
        "compare_k_dtheta.png and compare_dfz.png (one line per file); prints the Markdown. "
        "The design options (--steer-demand, --speeds, --set, ...) apply to every file. "
        "Progress is shown on stderr on a terminal (not when CI is set).\n\nExit codes: 0 "
        "done; 2 bad input; 3 model failure.")

PLOT_NAMES = ("compare_k_dtheta.png", "compare_dfz.png")


def labels_for(paths: list[Path]) -> list[str]:
    """A short name per file: its stem, or the path as given where stems repeat."""
    stems = [p.stem for p in paths]
    return [s if stems.count(s) == 1 else str(p) for s, p in zip(stems, paths, strict=True)]


@with_overrides(*DESIGN)
def command(
    base: Annotated[Path, typer.Argument(metavar="BASE", help="The base vehicle file, e.g. "
                                         "configs/clever.yaml.", show_default=False)],
    variants: Annotated[list[Path], typer.Argument(
        metavar="VARIANT...", help="One or more variant vehicle files, e.g. "
                                   "configs/variants/*.yaml.", show_default=False)],
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created if "
                                      "needed; files in it are replaced).")] = Path("compare"),
    no_plots: NoPlotsOpt = False,
    quiet: QuietOpt = False,
    overrides: Any = None,
) -> None:
    """Sweep every file and write the comparison."""
    paths = [base, *variants]
    configs = [load(p, overrides) for p in paths]
    from ..design.sweep import sweep
    from ..design.variants import compare_schedules
    from ..io import variants_report as report
    from ..io.staging import staged_output, write_text
    from .progress import Progress

    labels = labels_for(paths)
    schedules = []
    with Progress(len(configs)) as progress:
        for i, (label, cfg) in enumerate(zip(labels, configs, strict=True), start=1):
            progress.step(i, f"sweeping {label}")
            schedules.append(sweep(cfg))
    comparison = compare_schedules(schedules[0], schedules[1:], labels)
    markdown = report.variants_markdown(comparison)
    written = []
    with staged_output(out) as stage:
        for kind, writer in (("md", report.variants_markdown), ("csv", report.variants_csv),
                             ("json", report.variants_json)):
            text = markdown if kind == "md" else writer(comparison)
            write_text(stage / report.FILE_NAMES[kind], text)
            written.append(report.FILE_NAMES[kind])
        if not no_plots:
            from ..plots import save, variants_dfz_figure, variants_gain_figure

            save(variants_gain_figure(comparison), stage / PLOT_NAMES[0])
            save(variants_dfz_figure(comparison), stage / PLOT_NAMES[1])
            written += PLOT_NAMES
    if not quiet:
        typer.echo(markdown, nl=False)
        typer.echo(f"wrote {files_written(out, written)}")
