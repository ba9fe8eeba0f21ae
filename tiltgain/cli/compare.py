"""``tiltgain compare``: a base vehicle file against its variants, side by side."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .options import (
    PATH,
    ActuatorOpt,
    BandOpt,
    CriterionOpt,
    InfeasibleOpt,
    KMaxOpt,
    NoPlotsOpt,
    OutOpt,
    PointsPerDecadeOpt,
    QuietOpt,
    ReportPageOpt,
    SetOpt,
    SpeedsOpt,
    SteerDemandOpt,
    TolDbOpt,
    overrides,
)
from .progress import Progress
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

BaseArg = Annotated[Path, typer.Argument(metavar="BASE", help="The base vehicle file, e.g. "
                                         "configs/clever.yaml.", show_default=False,
                                         click_type=PATH)]
VariantsArg = Annotated[list[Path], typer.Argument(
    metavar="VARIANT...", help="One or more variant vehicle files, e.g. "
                               "configs/variants/*.yaml.", show_default=False, click_type=PATH)]


def command(
    base: BaseArg,
    variants: VariantsArg,
    out: OutOpt = Path("compare"),
    no_plots: NoPlotsOpt = False,
    report: ReportPageOpt = False,
    quiet: QuietOpt = False,
    steer_demand: SteerDemandOpt = None,
    criterion: CriterionOpt = None,
    band: BandOpt = None,
    speeds: SpeedsOpt = None,
    tol_db: TolDbOpt = None,
    k_max: KMaxOpt = None,
    infeasible: InfeasibleOpt = None,
    points_per_decade: PointsPerDecadeOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
) -> None:
    """Sweep every file and write the comparison."""
    from ..workflows.compare import write_comparison

    given = overrides(set_, steer_demand=steer_demand, criterion=criterion, band=band,
                      speeds=speeds, tol_db=tol_db, k_max=k_max, infeasible=infeasible,
                      points_per_decade=points_per_decade, actuator=actuator)
    with Progress(False if quiet else None) as progress:
        run = write_comparison(base, variants, out, overrides=given, plots=not no_plots,
                               progress=progress, report=report)
    if not quiet:
        typer.echo(run.markdown, nl=False)
        typer.echo(f"wrote {files_written(run.out, run.written)}")
