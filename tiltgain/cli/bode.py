"""``tiltgain bode``: Bode data and plot of ay/ayd and ΔFz/ayd at one speed (figures 20-23)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from ..units import kmh_to_ms
from .options import (
    ActuatorOpt,
    BandOpt,
    ConfigArg,
    CriterionOpt,
    FreqRangeOpt,
    KMaxOpt,
    OutOpt,
    PointsPerDecadeOpt,
    QuietOpt,
    SetOpt,
    SteerDemandOpt,
    TolDbOpt,
    check_out,
    check_speed,
    naming_vehicle_file,
    overrides,
    parse_formats,
)

HELP = ("Bode diagrams of ay/ayd and ΔFz/ayd at one speed for one or more steering gains "
        "(the paper's figures 20-23). Writes bode.png and bode.csv (freq_hz, gain, ay_mag_db, "
        "ay_phase_deg, dfz_mag_db, dfz_phase_deg); with --format mat bode.mat, the linear "
        "model at the speed as state-space matrices A, B, C, D (the plant of eq 59 and the "
        "closed loop of each gain, states, inputs and outputs named) for MATLAB."
        "\n\nExit codes: 0 done; 2 bad input; 3 model failure.")

SpeedOpt = Annotated[float, typer.Option("--speed", metavar="KMH", help="Speed [km/h].",
                                         show_default=False)]
GainOpt = Annotated[Optional[list[float]], typer.Option(
    "--gain", metavar="K", help="Steering gain Kδθ [rad/rad]; repeat for several lines. "
                                "[default: 0 and the schedule's gain at this speed, "
                                "as a sweep of the file holds it (K* on a held row)]")]
NoPlotsOpt = Annotated[bool, typer.Option("--no-plots", help="Skip bode.png.")]
FormatOpt = Annotated[Optional[list[str]], typer.Option(
    "--format", "-f", metavar="csv,mat",
    help="Data files to write: csv (bode.csv, bode.meta.json), mat (bode.mat: state-space "
         "matrices per gain); repeat or separate with commas. [default: csv]")]


def command(
    config: ConfigArg,
    speed: SpeedOpt,
    gain: GainOpt = None,
    out: OutOpt = Path("tiltgain-bode"),
    no_plots: NoPlotsOpt = False,
    formats: FormatOpt = None,
    freq_range: FreqRangeOpt = None,
    steer_demand: SteerDemandOpt = None,
    criterion: CriterionOpt = None,
    band: BandOpt = None,
    tol_db: TolDbOpt = None,
    k_max: KMaxOpt = None,
    points_per_decade: PointsPerDecadeOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Write Bode data and plot at one speed."""
    from ..workflows.arguments import check_gains
    from ..workflows.bode import BODE_FORMATS, write_bode

    given = overrides(set_, freq_range=freq_range, steer_demand=steer_demand,
                      criterion=criterion, band=band, tol_db=tol_db, k_max=k_max,
                      points_per_decade=points_per_decade, actuator=actuator)
    chosen = parse_formats(formats, BODE_FORMATS) if formats else ["csv"]
    check_speed(speed)
    check_gains(gain)
    check_out(out)
    with naming_vehicle_file(config, given):
        run = write_bode(config, kmh_to_ms(speed), out, overrides=given, gains=gain,
                         plots=not no_plots, formats=chosen)
    if not quiet:
        for note in run.notes:
            typer.echo(f"note: {note}", err=True)
        typer.echo(f"wrote {', '.join(str(run.out / n) for n in run.written)} "
                   f"(gains {', '.join(f'{k:.4g}' for k in run.gains)})")
