"""``tiltgain simulate``: a manoeuvre through the non-linear model for one or more settings."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from ..errors import ConfigError
from ..units import kmh_to_ms, ms_to_kmh
from .exit_codes import ExitCode
from .options import (
    ConfigArg,
    ManoeuvreArg,
    QuietOpt,
    check_gains,
    check_out_first,
    check_speed,
    load,
    time_limit,
    with_overrides,
)
from .report import metrics_table, roll_over_notes

HELP = ("Run a manoeuvre through the non-linear model (tyre and valve saturation, wheel "
        "lift) for one or more controller settings, to check a schedule before it goes on a "
        "vehicle.\n\nGive the gains with --schedule (the schedule.csv of `tiltgain sweep`, "
        "interpolated at the speed) and/or --gain K (repeatable; Kδd and Kθd then follow the "
        "steer demand law). Writes timeseries.csv, metrics.json and simulation.png (steer, "
        "ay, tilt and inner wheel load against time, one line per setting). A run that rolls "
        "over stops there and says so.\n\nExit codes: 0 done; 1 with --strict when a wheel "
        "lifted (or the vehicle rolled over); 2 bad input; 3 model or integrator failure.")


@with_overrides("steer_demand", "actuator", "set_")
def command(
    config: ConfigArg,
    manoeuvre: ManoeuvreArg,
    speed: Annotated[float, typer.Option("--speed", metavar="KMH", help="Forward speed, held "
                                         "constant [km/h].", show_default=False)],
    schedule: Annotated[Optional[Path], typer.Option(
        "--schedule", metavar="CSV", help="schedule.csv written by `tiltgain sweep`.")] = None,
    gain: Annotated[Optional[list[float]], typer.Option(
        "--gain", metavar="K", help="Fixed steering gain Kδθ [rad/rad]; repeatable.")] = None,
    ignore_digest: Annotated[bool, typer.Option(
        "--ignore-digest", help="Use a --schedule made from another vehicle file or other "
                                "settings (its config sha256 differs).")] = False,
    scale: Annotated[float, typer.Option(
        "--scale", metavar="FACTOR", help="Multiply the manoeuvre's amplitude (negative turns "
                                          "the other way).")] = 1.0,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")] = Path(
        "tiltgain-sim"),
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip simulation.png.")] = False,
    strict: Annotated[bool, typer.Option(
        "--strict", help="Exit with code 1 when a rear wheel lifts in any run.")] = False,
    quiet: QuietOpt = False,
    overrides: Any = None,
) -> None:
    """Simulate a manoeuvre."""
    check_speed(speed)
    if not (math.isfinite(scale) and 0.01 <= abs(scale) <= 100):
        raise ConfigError("--scale", "", f"must be in [0.01, 100] or [-100, -0.01], got "
                                         f"{scale:.6g}")
    if schedule is None and not gain:
        raise ConfigError("--gain", "", "give the gains: --schedule schedule.csv and/or "
                                        "--gain K")
    check_gains(gain)
    out = check_out_first(out)
    limit = time_limit()
    from ..plots.worker import plot_worker

    plotter = None if no_plots else plot_worker()   # imports matplotlib while the run computes
    cfg = load(config, overrides)
    from ..io.manoeuvre_file import check_scaled, load_manoeuvre
    from ..io.schedule_file import check_digest, read_schedule_csv
    from ..io.staging import staged_output, write_text
    from ..io.tables import metrics_json, timeseries_csv
    from ..nonlinear.limits import check_run
    from ..nonlinear.metrics import manoeuvre_metrics
    from ..nonlinear.runs import controller_settings, run_manoeuvre

    man = load_manoeuvre(manoeuvre)
    check_run(cfg.vehicle.nonlinear, man.duration, man.max_frequency(), man.source)
    if scale != 1.0:
        check_scaled(man, scale, "--scale")
        man = man.scaled(scale)
    table = read_schedule_csv(schedule) if schedule is not None else None
    notes = []
    if table is not None:
        if not ignore_digest:
            check_digest(table, cfg, str(config))
        lo, hi = (round(ms_to_kmh(float(x)), 6) for x in (table.speeds[0], table.speeds[-1]))
        if not lo <= speed <= hi:
            end = "first" if speed < lo else "last"
            notes.append(f"--speed {speed:g} km/h is outside the schedule's speeds "
                         f"({lo:g}-{hi:g} km/h): the gains of its {end} row are used, held "
                         "constant as the C header does")
    v = kmh_to_ms(speed)
    settings = controller_settings(cfg, v, gain or (), table)
    law = cfg.vehicle.controller.steer_demand
    runs = run_manoeuvre(cfg, man, v, settings, time_limit=limit)
    metrics = [manoeuvre_metrics(run, man) for run in runs]
    with staged_output(out) as stage:
        write_text(stage / "timeseries.csv", timeseries_csv(cfg, man, v, runs))
        write_text(stage / "metrics.json", metrics_json(cfg, man, v, table, metrics))
        names = ["timeseries.csv", "metrics.json"]
        if plotter is not None:
            from ..io.provenance import png_metadata
            from ..plots import save_figures, simulation_figure

            title = f"{cfg.name}\n{man.name}, {speed:g} km/h; --gain runs: {law} steer demand"
            plotter.submit(save_figures, [(simulation_figure, (runs, title),
                                           stage / "simulation.png",
                                           png_metadata(cfg, "simulation"))],
                           True)                 # opaque RGB PNG
            plotter.finish()
            names.append("simulation.png")
    for note in notes:
        typer.echo(f"note: {note}", err=True)
    if not quiet:
        typer.echo(metrics_table(f"{man.name} ({law} steer demand for --gain runs)", v,
                                 metrics))
        for note in roll_over_notes(metrics):
            typer.echo(f"note: {note}", err=True)
        typer.echo(f"wrote {', '.join(str(out / n) for n in names)}")
    if strict and any(m.wheel_lifted or m.rolled_over for m in metrics):
        typer.echo("tiltgain: --strict: a rear wheel lifted", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
