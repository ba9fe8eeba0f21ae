"""``tiltgain check``: recompute a look-up table and compare it with the committed one."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Optional

import typer

from .exit_codes import ExitCode
from .options import (
    PATH,
    ActuatorOpt,
    BandOpt,
    ConfigArg,
    CriterionOpt,
    KMaxOpt,
    PointsPerDecadeOpt,
    QuietOpt,
    RobustInfeasibleOpt,
    SetOpt,
    SpeedsOpt,
    SteerDemandOpt,
    TolDbOpt,
    naming_vehicle_file,
    overrides,
)
from .report import undecided_text

if TYPE_CHECKING:
    from ..config import Override

HELP = ("Recompute the look-up table of a vehicle file and compare it with committed "
        "outputs: every table format present in DIR (schedule.csv with its sidecar "
        "schedule.meta.json, schedule.h, schedule.json, schedule_cal.c/.h, schedule.dcm, "
        "schedule.cdfx, schedule.a2l, schedule.mat), or one FILE.\n\nBy default the check "
        "is exact: each table is written again with the settings it records (formats, --refine, "
        "--check-step, --max-rows, --nan-row, --c-prefix, --cal-prefix) and every file is "
        "compared byte for byte; each difference is listed with its file, line and both "
        "values, and a missing file fails. --tolerance compares values instead, each within "
        "its column's tolerance (|new - committed| <= atol*scale + rtol*|committed|, scale "
        "being the column's largest committed magnitude; docs/ci.md), for tables written by "
        "another tiltgain version; the report says so. A table is stale when it was made "
        "from another vehicle file (its config sha256), with other command-line overrides "
        "than this check's (--set, --speeds, ...) or with other settings than the ones given "
        "here: both are shown. Give the same design options as when the table was made.\n\n"
        "Exit codes: 0 the tables agree (or --update rewrote them); 1 a difference, drift or "
        "stale table, or the sweep leaves rows undecided; 2 bad input (also a committed file "
        "that is not a well-formed tiltgain table, named with its line and column); 3 model "
        "failure. Tables written by `sweep --robust STUDY.yaml` are checked with the same "
        "--robust STUDY.yaml.")

AgainstOpt = Annotated[Path, typer.Option(
    "--against", metavar="DIR|FILE", help="The committed table(s): a folder holding "
    "tiltgain's table files (every format present is checked), or one such file.",
    show_default=False, click_type=PATH)]
ToleranceOpt = Annotated[bool, typer.Option(
    "--tolerance", help="Compare values with each column's tolerance (docs/ci.md) instead of "
                        "the files byte for byte: for tables written by another tiltgain "
                        "version. Other text that differs (code, comments) is reported, not "
                        "failed.")]
RtolOpt = Annotated[Optional[float], typer.Option(
    "--rtol", metavar="R", help="Relative tolerance for every numeric column, replacing "
                                "each column's default (implies --tolerance).")]
AtolOpt = Annotated[Optional[float], typer.Option(
    "--atol", metavar="A", help="Absolute tolerance as a fraction of each column's "
                                "largest committed magnitude, replacing the defaults "
                                "(implies --tolerance).")]
ReportOpt = Annotated[Optional[Path], typer.Option(
    "--report", metavar="FILE", help="Also write the result: Markdown (for a pull request "
                                     "or $GITHUB_STEP_SUMMARY), or one self-contained HTML "
                                     "page when FILE ends in .html.", click_type=PATH)]
UpdateOpt = Annotated[bool, typer.Option(
    "--update", help="Rewrite the committed files with the new tables instead of "
                     "checking them: every file of every format present (schedule.csv "
                     "with schedule.meta.json, ...), with the settings they record (a "
                     "refined table is refined again) replaced by the ones given; csv, h and "
                     "json into an empty or new folder.")]
CPrefixOpt = Annotated[Optional[str], typer.Option(
    "--c-prefix", metavar="PREFIX",
    help="Prefix of the C identifiers [default: as the table records].", show_default=False)]
CalPrefixOpt = Annotated[Optional[str], typer.Option(
    "--cal-prefix", metavar="PREFIX",
    help="Prefix of the names in schedule.dcm, .cdfx and .a2l [default: as the table "
         "records].", show_default=False)]
NanRowOpt = Annotated[Optional[str], typer.Option(
    "--nan-row", metavar="highest|lowest",
    help="Row of a NaN speed in the C outputs [default: as the table records].",
    show_default=False)]
RefineOpt = Annotated[Optional[bool], typer.Option(
    "--refine/--no-refine", help="Whether the table was refined (sweep --refine) "
                                 "[default: as the table records].", show_default=False)]
CheckStepOpt = Annotated[Optional[float], typer.Option(
    "--check-step", metavar="KMH", help="Spacing of the check between breakpoints [km/h] "
                                        "[default: as the table records].",
    show_default=False)]
MaxRowsOpt = Annotated[Optional[int], typer.Option(
    "--max-rows", metavar="N", help="Most rows --refine may make [default: as the table "
                                    "records].", show_default=False)]
RobustOpt = Annotated[Optional[Path], typer.Option(
    "--robust", metavar="STUDY.yaml",
    help="The tables were written by `sweep --robust STUDY.yaml`: recompute the robust "
         "schedule over the study's vehicles (with --update, robust.csv and robust.json "
         "are rewritten too).", show_default=False, click_type=PATH)]


_SETTING_FLAGS = {"c_prefix": "--c-prefix", "cal_prefix": "--cal-prefix",
                  "nan_row": "--nan-row", "check_step_kmh": "--check-step",
                  "max_rows": "--max-rows"}


def update_command(config: Path, against: Path, given: Sequence[Override],
                   settings: Mapping[str, Any], robust: Optional[Path]) -> str:
    """The command line that rewrites the committed tables with this check's options
    (``tiltgain check CONFIG --against DIR [options] --update``), quoted for a POSIX shell."""
    import shlex

    args = ["tiltgain", "check", str(config), "--against", str(against)]
    for o in given:
        if o.origin == "--band":
            args += ["--band", *(str(v) for v in o.value)]
        elif o.origin.startswith("--") and o.origin != "--set":
            args += [o.origin, str(o.value)]
        else:
            args += ["--set", f"{o.key}={o.value}"]
    for key, value in settings.items():
        if value is None:
            continue
        if key == "refine":
            args.append("--refine" if value else "--no-refine")
        else:
            args += [_SETTING_FLAGS[key], f"{value:g}" if isinstance(value, float)
                     else str(value)]
    if robust is not None:
        args += ["--robust", str(robust)]
    return shlex.join([*args, "--update"])


def command(
    config: ConfigArg,
    against: AgainstOpt,
    tolerance: ToleranceOpt = False,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    report: ReportOpt = None,
    update: UpdateOpt = False,
    c_prefix: CPrefixOpt = None,
    cal_prefix: CalPrefixOpt = None,
    nan_row: NanRowOpt = None,
    refine: RefineOpt = None,
    check_step: CheckStepOpt = None,
    max_rows: MaxRowsOpt = None,
    robust: RobustOpt = None,
    quiet: QuietOpt = False,
    steer_demand: SteerDemandOpt = None,
    criterion: CriterionOpt = None,
    band: BandOpt = None,
    speeds: SpeedsOpt = None,
    tol_db: TolDbOpt = None,
    k_max: KMaxOpt = None,
    infeasible: RobustInfeasibleOpt = None,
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
    from ..workflows.arguments import check_tolerance

    rtol, atol = check_tolerance(rtol, "--rtol"), check_tolerance(atol, "--atol")
    from ..io.formats.provenance import check_settings

    check_settings(check_step_kmh=check_step, max_rows=max_rows, c_prefix=c_prefix,
                   cal_prefix=cal_prefix, nan_row=nan_row)
    settings = {"c_prefix": c_prefix, "cal_prefix": cal_prefix, "nan_row": nan_row,
                "refine": refine, "check_step_kmh": check_step, "max_rows": max_rows}
    command_line = update_command(config, against, given, settings, robust)
    with naming_vehicle_file(config, given):
        result = check_tables(config, against, overrides=given, tolerance=tolerance,
                              rtol=rtol, atol=atol, update=update, report=report,
                              settings=settings, robust_study=robust,
                              update_command=command_line)
    if result.undecided:
        typer.echo(f"tiltgain: check: {undecided_text(result.schedule)}; there is no table to "
                   "compare", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
    if update:
        if not quiet:
            typer.echo(f"updated {', '.join(str(p) for p in result.updated)} from {config}")
        return
    if not quiet or result.failed:
        typer.echo(check_text(str(config), result.checks, command_line), nl=False)
    if result.failed:
        robust_hint = False
        for c in result.failed:
            robust_recorded = [r for o, r, g in c.settings_differ
                               if o == "--robust" and g == "(none)"]
            if robust_recorded:
                typer.echo(f"tiltgain: check: hint: {c.path} is a robust schedule (written by "
                           f"`sweep --robust STUDY.yaml`, study {robust_recorded[0]}): check "
                           "it with --robust and that study file", err=True)
                robust_hint = True
                break
        stale = sum(c.stale for c in result.failed)
        update_hint = ("check and update it with --robust STUDY.yaml" if robust_hint
                       else f"update with: {command_line}")
        typer.echo(f"tiltgain: check: {len(result.failed)} of {len(result.checks)} tables fail "
                   f"({stale} stale); see above; {update_hint}", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
