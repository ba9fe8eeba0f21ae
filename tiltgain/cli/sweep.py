"""``tiltgain sweep``: the minimum steering gain at each speed, written as a look-up table."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Optional

import typer

from ..errors import ConfigError
from .exit_codes import ExitCode
from .options import (
    PATH,
    ActuatorOpt,
    BandOpt,
    ConfigArg,
    CriterionOpt,
    KMaxOpt,
    NoPlotsOpt,
    OutOpt,
    PointsPerDecadeOpt,
    QuietOpt,
    ReportPageOpt,
    RobustInfeasibleOpt,
    SetOpt,
    SpeedsOpt,
    SteerDemandOpt,
    TolDbOpt,
    check_out,
    naming_vehicle_file,
    overrides,
    parse_formats,
)
from .report import files_written, robust_table, schedule_table, strict_failure, undecided_text

if TYPE_CHECKING:
    from ..config import Override
    from ..plots.worker import InProcessPlotter, PlotWorker
    from ..workflows.sweep import SweepRun

HELP = ("Find the minimum steering gain Kδθ at each speed and write the look-up table.\n\n"
        "Writes schedule.csv (+ schedule.meta.json), schedule.h (C99/C++11) and schedule.json "
        "and, on request (--format), schedule_cal.c/.h (tables a calibration tool can "
        "address), schedule.dcm, schedule.cdfx, schedule.a2l and schedule.mat "
        "(MATLAB/Simulink: 1-D Lookup Table structs); unless --no-plots, "
        "schedule.png (Kδθ against speed, the paper's figure 32) and bode_<speed>kmh.png "
        "(figures 22-23) for at most 13 speeds spread over the table (--bode). Rows where "
        "no gain meets the criterion are decided by "
        "--infeasible (sweep.infeasible). After the sweep the interpolated schedule is "
        "checked every --check-step km/h, for the criterion and, with the compensated "
        "steer demand law, for its steady state (|ay/ayd - 1| within sweep.steady_state_tol); "
        "--refine adds breakpoints where it fails. All "
        "outputs appear together or not at all.\n\nExit codes: 0 done; 1 with --strict when "
        "a row does not meet the criterion, or when a row is left undecided (--infeasible "
        "fail: no table is written); 2 bad input; 3 model failure.")

FormatOpt = Annotated[Optional[list[str]], typer.Option(
    "--format", "-f", metavar="csv,h,json,c,dcm,cdfx,a2l,mat",
    help="Tables to write: csv, h (C header), json, c (schedule_cal.c/.h pair), dcm, "
         "cdfx, a2l, mat (MATLAB/Simulink MAT-file, Simulink.LookupTable layout; two speeds "
         "or more); repeat or "
         "separate with commas. [default: csv,h,json]")]
StrictOpt = Annotated[bool, typer.Option(
    "--strict", help="Exit with code 1 when any row does not meet the criterion, or the "
                     "interpolated schedule fails between rows that do (the criterion, or "
                     "the steady state's sweep.steady_state_tol).")]
CheckStepOpt = Annotated[float, typer.Option(
    "--check-step", metavar="KMH",
    help="Spacing of the check between breakpoints [km/h], 0.05-1000; 0 skips it.")]
RefineOpt = Annotated[bool, typer.Option(
    "--refine", help="Add breakpoints where the interpolated schedule fails the "
                     "criterion or the steady state's tolerance, until it passes or the "
                     "table has --max-rows rows.")]
MaxRowsOpt = Annotated[int, typer.Option("--max-rows", metavar="N",
                                         help="Most rows --refine may make.")]
CPrefixOpt = Annotated[Optional[str], typer.Option(
    "--c-prefix", metavar="PREFIX",
    help="Prefix of every C identifier, macro (in upper case) and include guard of "
         "schedule.h and schedule_cal.c/.h, so that two schedules link into one program: "
         "a letter, then letters, digits or '_', ending in '_', at most 16 characters. "
         "[default: from the vehicle file's name, clever.yaml -> clever_]",
    show_default=False)]
CalPrefixOpt = Annotated[Optional[str], typer.Option(
    "--cal-prefix", metavar="PREFIX",
    help="Prefix of the names in schedule.dcm, .cdfx and .a2l. [default: the C prefix, so "
         "that they are the C symbols]", show_default=False)]
NanRowOpt = Annotated[str, typer.Option(
    "--nan-row", metavar="highest|lowest",
    help="Row the C look-ups return for a NaN speed (the TILTGAIN_NAN_ROW default): "
         "'highest' speed, which steers least per unit demand, or 'lowest'.")]
BodeOpt = Annotated[str, typer.Option(
    "--bode", metavar="N|all",
    help="Bode plots to draw (bode_<speed>kmh.png): at most N, spread over the table's speeds "
         "(the first and the last among them), or 'all', one per speed; 0 draws none.")]
RobustOpt = Annotated[Optional[Path], typer.Option(
    "--robust", metavar="STUDY.yaml",
    help="Design one gain per speed that meets the criterion for the vehicle and every "
         "vehicle the study file samples (the nominal demand gains on all of them); also "
         "writes robust.csv and robust.json naming the vehicle that limits each speed.",
    show_default=False, click_type=PATH)]


FIGURE_MODULES = ("tiltgain.design.schedule", "tiltgain.design.bode", "tiltgain.plots.schedule")
"""What the drawing processes import once matplotlib is imported, while this process still
computes: the modules of the sweep's figures and of their data (a Schedule, BodeData), which
each drawing job names (tests/test_plot_worker.py holds the list complete)."""


def command(
    config: ConfigArg,
    out: OutOpt = Path("tiltgain-out"),
    formats: FormatOpt = None,
    no_plots: NoPlotsOpt = False,
    report: ReportPageOpt = False,
    strict: StrictOpt = False,
    check_step: CheckStepOpt = 1.0,
    refine: RefineOpt = False,
    max_rows: MaxRowsOpt = 64,
    c_prefix: CPrefixOpt = None,
    cal_prefix: CalPrefixOpt = None,
    nan_row: NanRowOpt = "highest",
    quiet: QuietOpt = False,
    bode: BodeOpt = "13",
    robust: RobustOpt = None,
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
    """Run the sweep and write the tables and plots."""
    from ..plots.worker import plot_worker

    # Started before anything else is imported: the drawing processes import matplotlib
    # while this one imports the model, reads the file and sweeps (tiltgain.plots.worker).
    plotter = None if no_plots else plot_worker(2, FIGURE_MODULES)
    try:
        run = _run(config, out, formats, plotter, report, check_step, refine, max_rows,
                   c_prefix, cal_prefix, nan_row, quiet, bode, robust,
                   overrides(set_, steer_demand=steer_demand, criterion=criterion, band=band,
                             speeds=speeds, tol_db=tol_db, k_max=k_max,
                             infeasible=infeasible, points_per_decade=points_per_decade,
                             actuator=actuator))
    finally:
        if plotter is not None:
            plotter.close()
    if not quiet or run.schedule.undecided:
        _report(run, quiet)
    failure = strict_failure(run.schedule)
    if strict and failure:
        typer.echo(f"tiltgain: --strict: {failure}", err=True)
        raise typer.Exit(ExitCode.NOT_MET)


def _run(config: Path, out: Path, formats: list[str] | None,
         plotter: PlotWorker | InProcessPlotter | None, report: bool, check_step: float,
         refine: bool, max_rows: int, c_prefix: str | None, cal_prefix: str | None,
         nan_row: str, quiet: bool, bode: str, robust: Path | None,
         given: list[Override]) -> SweepRun:
    """The options checked, then :func:`~tiltgain.workflows.sweep.write_sweep`."""
    from ..io.formats.provenance import check_settings
    from ..io.formats.tables import DEFAULT_FORMATS, FORMATS
    from ..workflows.sweep import write_sweep
    from .progress import Progress

    chosen = parse_formats(formats, FORMATS) if formats else list(DEFAULT_FORMATS)
    check_out(out)
    check_settings(check_step_kmh=check_step, max_rows=max_rows, c_prefix=c_prefix,
                   cal_prefix=cal_prefix, nan_row=nan_row)
    bode_plots = _bode_plots(bode)
    with naming_vehicle_file(config, given), Progress(False if quiet else None) as progress:
        return write_sweep(config, out, overrides=given, formats=chosen,
                           plots=plotter is not None, check_step_kmh=check_step,
                           refine=refine, max_rows=max_rows, c_prefix=c_prefix,
                           cal_prefix=cal_prefix, nan_row=nan_row, robust_study=robust,
                           bode_plots=bode_plots, progress=progress, report=report,
                           plotter=plotter)


def _bode_plots(text: str) -> int | None:
    """``--bode``: a count >= 0, or None for ``all``; else exit 2 naming the option."""
    value = text.strip().lower()
    if value == "all":
        return None
    if not (value.isascii() and value.isdigit()) or len(value) > 6:
        raise ConfigError("--bode", "", f"must be a number of plots (0 or more) or 'all', "
                          f"got {text[:40]!r}")
    return int(value)


def _report(run: SweepRun, quiet: bool) -> None:
    """The schedule, the robust table, the notes and the files written (or why none were)."""
    if not quiet:
        typer.echo(schedule_table(run.schedule))
        if run.robust is not None and not run.schedule.undecided:
            typer.echo(robust_table(run.robust))
        for report in (*run.schedule.reports, *run.schedule.printed):
            typer.echo(f"note: {report}", err=True)
    if run.schedule.undecided:
        typer.echo(f"tiltgain: {undecided_text(run.schedule)}; no table written", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
    typer.echo(f"wrote {files_written(run.out, run.written)}")
    n = len(run.schedule.rows)
    if run.written and "schedule.png" in run.written and 0 < len(run.bode_speeds) < n:
        shown = ", ".join(f"{v:g}" for v in run.bode_speeds) or "none"
        typer.echo(f"Bode plots for {len(run.bode_speeds)} of {n} speeds ({shown} km/h); "
                   "--bode all draws one per speed")
