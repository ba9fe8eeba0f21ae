"""``tiltgain linearise``: the non-linear model linearised at rest against the design model."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..errors import ConfigError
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
)

HELP = ("The non-linear model linearised numerically about its upright equilibrium (central "
        "differences; the step is checked at twice its size) at one or more speeds: its "
        "poles, and ay/ayd, ΔFz/ayd (SDTC at the design's gains) and θ/θd beside the design "
        "model's (hydraulics.actuator) and the linear model's with the non-linear model's "
        "gains at rest. Writes linearise.json (poles, A, B, C, D, differences), "
        "linearise.csv (magnitude and phase on 0.01-10 Hz) and an overlay Bode plot "
        "linearise_<V>kmh.png per speed.\n\nExit codes: 0 done; 2 bad input; 3 model "
        "failure.")

SpeedsOpt = Annotated[list[float], typer.Option(
    "--speed", metavar="KMH", help="Forward speed [km/h]; repeat for several speeds.",
    show_default=False)]
GainOpt = Annotated[Optional[float], typer.Option(
    "--gain", metavar="K", help="Steering gain Kδθ of the closed loops [rad/rad]. "
                                "[default: the schedule's gain at each speed, as a "
                                "sweep of the file holds it (K* on a held row)]")]
StepOpt = Annotated[float, typer.Option(
    "--step", metavar="H", help="Central-difference step relative to each state's size.")]

MAX_SPEEDS = 20
"""Most ``--speed`` values of one run."""


def command(
    config: ConfigArg,
    speed: SpeedsOpt,
    gain: GainOpt = None,
    step: StepOpt = 1e-6,
    out: OutOpt = Path("tiltgain-linearise"),
    no_plots: NoPlotsOpt = False,
    quiet: QuietOpt = False,
    steer_demand: SteerDemandOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
) -> None:
    """Linearise the non-linear model and compare it with the design model."""
    from ..io.reports.linearisation import linearise_table
    from ..workflows.arguments import check_gains
    from ..workflows.linearise import write_linearisation

    given = overrides(set_, steer_demand=steer_demand, actuator=actuator)
    if len(speed) > MAX_SPEEDS:
        raise ConfigError("--speed", "", f"given {len(speed)} times; at most {MAX_SPEEDS}")
    for v in speed:
        check_speed(v)
    from ..io.formats.text import float_text

    seen: dict[str, float] = {}
    for v in speed:   # each speed is a row of linearise.csv and a plot's name
        if (text := float_text(v)) in seen:
            raise ConfigError("--speed", "", f"{seen[text]:.12g} and {v:.12g} km/h are both "
                              f"{text} km/h in the outputs (6 significant digits): give each "
                              "speed once")
        seen[text] = v
    check_gains(None if gain is None else [gain])
    if not (math.isfinite(step) and 1e-10 <= step <= 1e-2):
        raise ConfigError("--step", "", f"must be in [1e-10, 0.01], got {step:.6g}")
    check_out(out)
    with naming_vehicle_file(config, given):
        run = write_linearisation(config, [kmh_to_ms(v) for v in speed], out,
                                  overrides=given, plots=not no_plots, step=step, gain=gain)
    if not quiet:
        typer.echo(linearise_table(run.config, run.runs))
        for note in run.notes:
            typer.echo(f"note: {note}", err=True)
        typer.echo(f"wrote {', '.join(str(run.out / n) for n in run.written)}")
