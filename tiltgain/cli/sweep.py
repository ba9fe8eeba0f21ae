"""``tiltgain sweep``: the minimum steering gain at each speed, written as a look-up table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from ..errors import ConfigError
from .exit_codes import ExitCode
from .options import (
    DESIGN,
    ConfigArg,
    NoPlotsOpt,
    QuietOpt,
    check_calibration_options,
    check_out_first,
    design_schedule,
    load,
    parse_formats,
    undecided_text,
    with_overrides,
)
from .report import files_written, robust_table, schedule_table

HELP = ("Find the minimum steering gain Kδθ at each speed and write the look-up table.\n\n"
        "Writes schedule.csv (+ schedule.meta.json), schedule.h (C99/C++11) and schedule.json "
        "and, on request (--format), schedule_cal.c/.h (tables a calibration tool can "
        "address), schedule.dcm, schedule.cdfx and schedule.a2l; unless --no-plots, "
        "schedule.png (Kδθ against speed, the paper's figure 32) and bode_<speed>kmh.png "
        "(figures 22-23). Rows where no gain meets the criterion are decided by "
        "--infeasible (sweep.infeasible). After the sweep the interpolated schedule is "
        "checked every --check-step km/h; --refine adds breakpoints where it fails. All "
        "outputs appear together or not at all.\n\nExit codes: 0 done; 1 with --strict when "
        "a row does not meet the criterion, or when a row is left undecided (--infeasible "
        "fail: no table is written); 2 bad input; 3 model failure.")


@with_overrides(*DESIGN)
def command(
    config: ConfigArg,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created if "
                                      "needed; replaced as a whole when the run succeeds).")
         ] = Path("tiltgain-out"),
    formats: Annotated[Optional[list[str]], typer.Option(
        "--format", "-f", metavar="csv,h,json,c,dcm,cdfx,a2l",
        help="Tables to write: csv, h (C header), json, c (schedule_cal.c/.h pair), dcm, "
             "cdfx, a2l; repeat or separate with commas. [default: csv,h,json]")] = None,
    no_plots: NoPlotsOpt = False,
    strict: Annotated[bool, typer.Option(
        "--strict", help="Exit with code 1 when any row does not meet the criterion, or the "
                         "interpolated schedule fails between rows that do.")] = False,
    check_step: Annotated[float, typer.Option(
        "--check-step", metavar="KMH",
        help="Spacing of the check between breakpoints [km/h], 0.05-1000; 0 skips it.")] = 1.0,
    refine: Annotated[bool, typer.Option(
        "--refine", help="Add breakpoints where the interpolated schedule fails the "
                         "criterion, until it passes or the table has --max-rows rows.")] = False,
    max_rows: Annotated[int, typer.Option(
        "--max-rows", metavar="N", help="Most rows --refine may make.")] = 64,
    cal_prefix: Annotated[str, typer.Option(
        "--cal-prefix", metavar="PREFIX",
        help="Prefix of the names in schedule.dcm, .cdfx and .a2l.")] = "tiltgain_",
    nan_row: Annotated[str, typer.Option(
        "--nan-row", metavar="highest|lowest",
        help="Row the C look-ups return for a NaN speed (the TILTGAIN_NAN_ROW default): "
             "'highest' speed, which steers least per unit demand, or 'lowest'.")] = "highest",
    quiet: QuietOpt = False,
    robust: Annotated[Optional[Path], typer.Option(
        "--robust", metavar="STUDY.yaml",
        help="Design one gain per speed that meets the criterion for the vehicle and every "
             "vehicle the study file samples (the nominal demand gains on all of them); also "
             "writes robust.csv and robust.json naming the vehicle that limits each speed.",
        show_default=False)] = None,
    overrides: Any = None,
) -> None:
    """Run the sweep and write the tables and plots."""
    import math

    from ..plots.worker import plot_worker

    plotter = None if no_plots else plot_worker(2)  # import matplotlib while the sweep runs
    from ..io.tables import DEFAULT_FORMATS, FORMATS, outputs

    chosen = parse_formats(formats, FORMATS) if formats else list(DEFAULT_FORMATS)
    out = check_out_first(out)
    if not (math.isfinite(check_step) and (check_step == 0 or 0.05 <= check_step <= 1000)):
        raise ConfigError("--check-step", "", "must be 0 (no check) or 0.05-1000 km/h, got "
                          f"{check_step:g}")
    if max_rows < 2 or max_rows > 10000:
        raise ConfigError("--max-rows", "", f"must be between 2 and 10000, got {max_rows}")
    check_calibration_options(cal_prefix, nan_row)
    cfg = load(config, overrides)
    from ..io.staging import staged_output, write_text

    schedule, rb = design_schedule(cfg, robust, check_step_kmh=check_step, refine=refine,
                                   max_rows=max_rows)
    if schedule.undecided:
        if not quiet:
            typer.echo(schedule_table(schedule))
            for report in schedule.reports:
                typer.echo(f"note: {report}", err=True)
        typer.echo(f"tiltgain: {undecided_text(schedule)}; no table written", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
    written = []
    with staged_output(out) as stage:
        for fmt in chosen:
            for name, text in outputs(schedule, fmt, cal_prefix, nan_row):
                write_text(stage / name, text)
                written.append(name)
        if rb is not None:
            from ..io.scale_tables import robust_csv, robust_json

            write_text(stage / "robust.csv", robust_csv(rb))
            write_text(stage / "robust.json", robust_json(rb))
            written += ["robust.csv", "robust.json"]
        if plotter is not None:
            written += _plots(schedule, stage, plotter)
    if not quiet:
        typer.echo(schedule_table(schedule))
        if rb is not None:
            typer.echo(robust_table(rb))
        for report in schedule.reports:
            typer.echo(f"note: {report}", err=True)
        typer.echo(f"wrote {files_written(out, written)}")
    between_fails = schedule.check is not None and not schedule.check.passes
    if strict and (not schedule.all_ok or between_fails):
        bad = sum(r.status != "ok" for r in schedule.rows)
        what = f"{bad} of {len(schedule.rows)} speeds do not meet the criterion"
        if between_fails:
            what += "; the interpolated schedule fails between rows that meet it"
        typer.echo(f"tiltgain: --strict: {what}", err=True)
        raise typer.Exit(ExitCode.NOT_MET)


def _plots(schedule: Any, stage: Path, plotter: Any) -> list[str]:
    """schedule.png and one Bode plot per speed, into ``stage``."""
    from ..design.bode import bode_data, with_dtc
    from ..io.provenance import png_metadata
    from ..io.tables import bode_plot_name
    from ..plots import submit_sweep_figures

    cfg = schedule.config
    names = ["schedule.png"]
    law = cfg.vehicle.controller.steer_demand
    items = [(with_dtc(cfg, bode_data(cfg, row.speed_ms, (0.0, row.K_dtheta))),
              f"{row.speed_kmh:g} km/h ({row.status})")
             for row in schedule.rows]
    targets = []
    for row in schedule.rows:
        name = bode_plot_name(row.speed_ms)
        targets.append((stage / name, png_metadata(cfg, f"bode {row.speed_kmh:g} km/h")))
        names.append(name)
    submit_sweep_figures(plotter, schedule, (stage / "schedule.png",
                                             png_metadata(cfg, "schedule")),
                         items, targets, f"DTC and the scheduled gain, {law} steer demand; "
                                         "shaded: criterion band")
    plotter.finish()
    return names
