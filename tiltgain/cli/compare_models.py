"""``tiltgain compare-models``: the paper's section 5, linear against non-linear model."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..units import kmh_to_ms
from .options import (
    ActuatorOpt,
    ConfigArg,
    NoPlotsOpt,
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
from .report import comparison_table

HELP = ("The paper's section 5: three chirps (±45° at the steering wheel, ±10° of tilt "
        "demand, and the two combined under DTC) through the linear and the non-linear model "
        "at one speed. Writes chirps.csv (both models' responses), fit.json (normalised RMS "
        "errors), overlay plots chirp_*.png (figures 14-19), fit_*.png, and tilt_fit.png: the "
        "non-linear tilt response against the first-order lag of eq 57 and the best-fitting "
        "one (figure 12).\n\nExit codes: 0 done; 2 bad input; 3 model or integrator failure.")

SpeedOpt = Annotated[float, typer.Option("--speed", metavar="KMH",
                                         help="Forward speed [km/h].")]
F0Opt = Annotated[float, typer.Option("--f0", metavar="HZ", help="Start of the sweep [Hz].")]
F1Opt = Annotated[float, typer.Option("--f1", metavar="HZ", help="End of the sweep [Hz].")]
LengthOpt = Annotated[float, typer.Option("--length", metavar="S",
                                          help="Duration of the sweep [s].")]
ScaleOpt = Annotated[float, typer.Option(
    "--scale", metavar="FACTOR", help="Multiply both chirp amplitudes (45° and 10°).")]


def command(
    config: ConfigArg,
    speed: SpeedOpt = 30.0,
    f0: F0Opt = 0.1,
    f1: F1Opt = 2.0,
    length: LengthOpt = 10.0,
    scale: ScaleOpt = 1.0,
    out: OutOpt = Path("tiltgain-compare"),
    no_plots: NoPlotsOpt = False,
    quiet: QuietOpt = False,
    steer_demand: SteerDemandOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
) -> None:
    """Compare the linear and non-linear models."""
    from ..workflows.arguments import check_chirps
    from ..workflows.compare_models import write_model_comparison
    from .progress import Progress

    given = overrides(set_, steer_demand=steer_demand, actuator=actuator)
    check_speed(speed)
    check_chirps(f0, f1, length, scale)
    check_out(out)
    with naming_vehicle_file(config, given), Progress(False if quiet else None) as progress:
        run = write_model_comparison(config, kmh_to_ms(speed), out, overrides=given, f0=f0,
                                     f1=f1, length=length, scale=scale, plots=not no_plots,
                                     time_limit=time_limit(), progress=progress)
    if not quiet:
        typer.echo(comparison_table(run.config, run.comparison))
        typer.echo(f"wrote {', '.join(str(run.out / n) for n in run.written)}")
