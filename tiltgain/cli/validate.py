"""``tiltgain validate``: check a vehicle file and stop."""

from __future__ import annotations

from pathlib import Path

import typer

from .options import ConfigArg, SetOpt, naming_vehicle_file, overrides

HELP = ("Check a vehicle file and stop: every key present, known, typed, finite and physical, "
        "and the linear model stable at every speed of the sweep. Prints the assumed values "
        "with their reasons.\n\nExit codes: 0 valid; 2 bad input (one line naming the file, "
        "key and problem); 3 the linear model is unstable at a speed.")


def command(config: ConfigArg, set_: SetOpt = None) -> None:
    """Check a vehicle file."""
    from ..workflows.vehicle import validate_vehicle

    given = overrides(set_)
    with naming_vehicle_file(config, given):
        cfg = validate_vehicle(config, given)
    typer.echo(f"{Path(config)}: ok ({cfg.name}; {len(cfg.sweep.speeds)} speeds)")
    for key, reason in cfg.assumptions.items():
        typer.echo(f"  assumed {key}: {' '.join(str(reason).split())}")   # one line each
    for key, value in cfg.overrides.items():
        typer.echo(f"  from the command line {key} = {value}")
    for note in cfg.notes:
        typer.echo(f"  note: {note}")
