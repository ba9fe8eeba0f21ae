"""``tiltgain simulate``: a manoeuvre through the non-linear model for one or more settings."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..units import kmh_to_ms
from .exit_codes import ExitCode
from .options import (
    PATH,
    ActuatorOpt,
    ConfigArg,
    EngineOpt,
    ManoeuvreArg,
    OutOpt,
    QuietOpt,
    SetOpt,
    SteerDemandOpt,
    check_out,
    check_speed,
    naming_vehicle_file,
    overrides,
    time_limit,
)
from .report import metrics_table, outside_schedule_note, roll_over_notes

HELP = ("Run a manoeuvre through the non-linear model (tyre and valve saturation, wheel "
        "lift) for one or more controller settings, to check a schedule before it goes on a "
        "vehicle.\n\nGive the gains with --schedule (the schedule.csv of `tiltgain sweep`, "
        "interpolated at the speed) and/or --gain K (repeatable; Kδd and Kθd then follow the "
        "steer demand law). Writes timeseries.csv, metrics.json and simulation.png (steer, "
        "ay, tilt and inner wheel load against time, one line per setting). A run that rolls "
        "over stops there and says so.\n\nExit codes: 0 done; 1 with --strict when a wheel "
        "lifted (or the vehicle rolled over); 2 bad input; 3 model or integrator failure.")

SpeedOpt = Annotated[float, typer.Option("--speed", metavar="KMH", help="Forward speed, held "
                                         "constant [km/h].", show_default=False)]
ScheduleOpt = Annotated[Optional[Path], typer.Option(
    "--schedule", metavar="CSV", help="schedule.csv written by `tiltgain sweep`.", click_type=PATH)]
GainOpt = Annotated[Optional[list[float]], typer.Option(
    "--gain", metavar="K", help="Fixed steering gain Kδθ [rad/rad]; repeatable.")]
IgnoreDigestOpt = Annotated[bool, typer.Option(
    "--ignore-digest", help="Use a --schedule made for another vehicle: one whose vehicle "
                            "sha256 (the vehicle's values with the overrides, sweep "
                            "settings left out) differs from this run's.")]
ScaleOpt = Annotated[float, typer.Option(
    "--scale", metavar="FACTOR", help="Multiply the manoeuvre's amplitude (negative turns "
                                      "the other way).")]
NoPlotsOpt = Annotated[bool, typer.Option("--no-plots", help="Skip simulation.png.")]
StrictOpt = Annotated[bool, typer.Option(
    "--strict", help="Exit with code 1 when a rear wheel lifts in any run.")]


def command(
    config: ConfigArg,
    manoeuvre: ManoeuvreArg,
    speed: SpeedOpt,
    schedule: ScheduleOpt = None,
    gain: GainOpt = None,
    ignore_digest: IgnoreDigestOpt = False,
    scale: ScaleOpt = 1.0,
    out: OutOpt = Path("tiltgain-sim"),
    no_plots: NoPlotsOpt = False,
    strict: StrictOpt = False,
    quiet: QuietOpt = False,
    steer_demand: SteerDemandOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
    engine: EngineOpt = "auto",
) -> None:
    """Simulate a manoeuvre."""
    from ..workflows.arguments import check_gains, check_gains_given, check_simulation_scale
    from ..workflows.simulate import write_simulation

    given = overrides(set_, steer_demand=steer_demand, actuator=actuator)
    check_speed(speed)
    check_simulation_scale(scale)
    check_gains_given(check_gains(gain), schedule)
    check_out(out)
    from .progress import Progress

    with naming_vehicle_file(config, given), Progress(False if quiet else None) as progress:
        run = write_simulation(config, manoeuvre, kmh_to_ms(speed), out, overrides=given,
                               gains=gain or (), schedule=schedule, ignore_digest=ignore_digest,
                               scale=scale, plots=not no_plots, time_limit=time_limit(),
                               progress=progress, engine=engine)
    note = None if run.table is None else outside_schedule_note(run.table, speed)
    if note:
        typer.echo(f"note: {note}", err=True)
    if not quiet:
        law = run.config.vehicle.controller.steer_demand
        typer.echo(metrics_table(f"{run.manoeuvre.name} ({law} steer demand for --gain runs)",
                                 run.speed, run.metrics))
        for text in roll_over_notes(run.metrics):
            typer.echo(f"note: {text}", err=True)
        typer.echo(f"wrote {', '.join(str(run.out / n) for n in run.written)}")
    if strict and any(m.wheel_lifted or m.rolled_over for m in run.metrics):
        typer.echo("tiltgain: --strict: a rear wheel lifted", err=True)
        raise typer.Exit(ExitCode.NOT_MET)
