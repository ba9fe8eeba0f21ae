"""``tiltgain check``: recompute a look-up table and compare it with the committed one."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ConfigError
from .exit_codes import ExitCode
from .options import (
    ActuatorOpt,
    BandOpt,
    ConfigArg,
    CriterionOpt,
    InfeasibleOpt,
    KMaxOpt,
    PointsPerDecadeOpt,
    QuietOpt,
    SetOpt,
    SpeedsOpt,
    SteerDemandOpt,
    TolDbOpt,
    check_calibration_options,
    naming_vehicle_file,
    overrides,
)
from .report import undecided_text

HELP = ("Recompute the look-up table of a vehicle file in memory and compare it with committed "
        "outputs: every table format present in DIR (schedule.csv with its sidecar "
        "schedule.meta.json, schedule.h, schedule.json, schedule_cal.c/.h, schedule.dcm, "
        "schedule.cdfx, schedule.a2l), or one FILE. A value passes when |new - committed| <= "
        "atol*scale + rtol*|committed|, scale being the column's largest committed magnitude; "
        "each column has its default tolerances (docs/ci.md). A table is stale when it was "
        "made from another vehicle file (its config sha256) or with other command-line "
        "overrides than this check's (--set, --speeds, ...): both digests and both sets of "
        "overrides are shown. A table written by another tiltgain version is not a failure by "
        "itself. Give the same design options as when the table was made.\n\nExit codes: 0 "
        "the tables agree (or --update rewrote them); 1 drift or stale (each speed and column "
        "that moved is listed), or the sweep leaves rows undecided; 2 bad input; 3 model "
        "failure. Tables written by `sweep --robust STUDY.yaml` are checked with the same "
        "--robust STUDY.yaml.")

AgainstOpt = Annotated[Path, typer.Option(
    "--against", metavar="DIR|FILE", help="The committed table(s): a folder holding "
    "tiltgain's table files (every format present is checked), or one such file.",
    show_default=False)]
RtolOpt = Annotated[Optional[float], typer.Option(
    "--rtol", metavar="R", help="Relative tolerance for every numeric column, replacing "
                                "each column's default (docs/ci.md).")]
AtolOpt = Annotated[Optional[float], typer.Option(
    "--atol", metavar="A", help="Absolute tolerance as a fraction of each column's "
                                "largest committed magnitude, replacing the defaults.")]
ReportOpt = Annotated[Optional[Path], typer.Option(
    "--report", metavar="FILE", help="Also write the result as Markdown (for a pull "
                                     "request or a CI summary).")]
UpdateOpt = Annotated[bool, typer.Option(
    "--update", help="Rewrite the committed files with the new tables instead of "
                     "checking them: every file of every format present (schedule.csv "
                     "with schedule.meta.json, ...); csv, h and json into an empty or new "
                     "folder.")]
CalPrefixOpt = Annotated[str, typer.Option(
    "--cal-prefix", metavar="PREFIX",
    help="Prefix of the names in schedule.dcm, .cdfx and .a2l (as given to sweep).")]
NanRowOpt = Annotated[str, typer.Option(
    "--nan-row", metavar="highest|lowest",
    help="Row of a NaN speed in the C outputs (as given to sweep).")]
RobustOpt = Annotated[Optional[Path], typer.Option(
    "--robust", metavar="STUDY.yaml",
    help="The tables were written by `sweep --robust STUDY.yaml`: recompute the robust "
         "schedule over the study's vehicles (with --update, robust.csv and robust.json "
         "are rewritten too).", show_default=False)]


def _tolerance(value: Optional[float], flag: str) -> Optional[float]:
    if value is not None and not (math.isfinite(value) and value >= 0):
        raise ConfigError(flag, "", f"must be a finite number >= 0, got {value:g}")
    return value


def command(
    config: ConfigArg,
    against: AgainstOpt,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    report: ReportOpt = None,
    update: UpdateOpt = False,
    cal_prefix: CalPrefixOpt = "tiltgain_",
    nan_row: NanRowOpt = "highest",
    robust: RobustOpt = None,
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
    """Compare committed tables with a fresh sweep."""
    from ..io.reports.check_report import check_text
    from ..workflows.check import check_tables

    given = overrides(set_, steer_demand=steer_demand, criterion=criterion, band=band,
                      speeds=speeds, tol_db=tol_db, k_max=k_max, infeasible=infeasible,
                      points_per_decade=points_per_decade, actuator=actuator)
    rtol, atol = _tolerance(rtol, "--rtol"), _tolerance(atol, "--atol")
    check_calibration_options(cal_prefix, nan_row)
    with naming_vehicle_file(config, given):
        result = check_tables(config, against, overrides=given, rtol=rtol, atol=atol,
                              update=update, report=report, cal_prefix=cal_prefix,
                              nan_row=nan_row, robust_study=robust)
    if result.undecided:
        typer.echo(f"tiltgain: check: {undecided_text(result.schedule)}; there is no table to "
                   "compare", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
    if update:
        if not quiet:
            typer.echo(f"updated {', '.join(str(p) for p in result.updated)} from {config}")
        return
    if not quiet or result.failed:
        typer.echo(check_text(str(config), result.checks), nl=False)
    if result.failed:
        stale = sum(c.stale for c in result.failed)
        typer.echo(f"tiltgain: check: {len(result.failed)} of {len(result.checks)} tables fail "
                   f"({stale} stale); see above", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
