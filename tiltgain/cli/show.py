"""``tiltgain show``: the resolved vehicle file, every value with where it came from."""

from __future__ import annotations

import typer

from .options import (
    ActuatorOpt,
    BandOpt,
    ConfigArg,
    CriterionOpt,
    InfeasibleOpt,
    KMaxOpt,
    PointsPerDecadeOpt,
    SetOpt,
    SpeedsOpt,
    SteerDemandOpt,
    TolDbOpt,
    naming_vehicle_file,
    overrides,
)

HELP = ("Print the resolved vehicle file: the file with every base it extends merged in, each "
        "value with the file and line it came from (or the option that set it) and 'assumed' "
        "for the values the files mark as not in Table 1. The output is itself a valid vehicle "
        "file with the same digest (with --set or other overrides: the digest of the values "
        "used, the run's resolved digest, which the header names).\n\nExit codes: 0 done; "
        "2 bad input.")


def command(
    config: ConfigArg,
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
    """Print the resolved vehicle file."""
    from ..workflows.vehicle import show_vehicle

    given = overrides(set_, steer_demand=steer_demand, criterion=criterion, band=band,
                      speeds=speeds, tol_db=tol_db, k_max=k_max, infeasible=infeasible,
                      points_per_decade=points_per_decade, actuator=actuator)
    with naming_vehicle_file(config, given):
        text = show_vehicle(config, given)
    typer.echo(text, nl=False)
