"""``tiltgain sensitivity``: elasticity of the scheduled gain to every vehicle parameter."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .options import (
    ActuatorOpt,
    BandOpt,
    ConfigArg,
    CriterionOpt,
    InfeasibleOpt,
    KMaxOpt,
    NoPlotsOpt,
    OutOpt,
    PointsPerDecadeOpt,
    QuietOpt,
    SetOpt,
    SpeedsOpt,
    SteerDemandOpt,
    TolDbOpt,
    naming_vehicle_file,
    overrides,
)
from .report import sensitivity_notes, sensitivity_table

HELP = ("Elasticity of the scheduled gain Kδθ to every numeric vehicle parameter at every "
        "speed: the percent change of the gain per percent change of the parameter, from the "
        "exact solver by central differences at two step sizes (1e-3 reported, 1e-4 as a "
        "check; where they disagree the gain is not smooth there and the cell is listed). The "
        "gain is the one the schedule of the same file holds (sweep.infeasible, "
        "--infeasible): on a held row K*, the gain at the feasibility boundary V* (each "
        "perturbed vehicle's own), on a least-rise row the least-rise gain; under 'fail' such "
        "rows (no table) carry the least-rise gain, status infeasible.\n\n"
        "Writes sensitivity.csv (one row per parameter, sorted by influence, assumed values "
        "marked), sensitivity.json (both steps) and, unless --no-plots, sensitivity.png (a "
        "heat-map). A cell where a perturbed vehicle is unstable is left empty (and "
        "listed).\n\nExit codes: 0 done; 2 bad input; 3 model failure (the vehicle's "
        "linear model is unstable at a speed).")

TopOpt = Annotated[int, typer.Option("--top", metavar="N", min=1,
                                     help="Parameters to print and plot.")]


def command(
    config: ConfigArg,
    out: OutOpt = Path("tiltgain-sensitivity"),
    top: TopOpt = 15,
    no_plots: NoPlotsOpt = False,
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
    """Compute and write the elasticities."""
    from ..workflows.sensitivity import write_sensitivity
    from .progress import Progress

    given = overrides(set_, steer_demand=steer_demand, criterion=criterion, band=band,
                      speeds=speeds, tol_db=tol_db, k_max=k_max, infeasible=infeasible,
                      points_per_decade=points_per_decade, actuator=actuator)
    with naming_vehicle_file(config, given), Progress(False if quiet else None) as progress:
        run = write_sensitivity(config, out, overrides=given, plots=not no_plots, top=top,
                                progress=progress)
    if quiet:
        return
    typer.echo(sensitivity_table(run.sensitivity, top))
    for note in (*run.left_out, *sensitivity_notes(run.sensitivity)):
        typer.echo(f"note: {note}", err=True)
    typer.echo(f"wrote {', '.join(str(run.out / n) for n in run.written)}")
