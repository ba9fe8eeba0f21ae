"""``tiltgain validate``: check a vehicle file and stop."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from .options import ConfigArg, load, with_overrides

HELP = ("Check a vehicle file and stop: every key present, known, typed, finite and physical, "
        "and the linear model stable at every speed of the sweep. Prints the assumed values "
        "with their reasons.\n\nExit codes: 0 valid; 2 bad input (one line naming the file, "
        "key and problem); 3 the linear model is unstable at a speed.")


@with_overrides("set_")
def command(config: ConfigArg, overrides: Any = None) -> None:
    """Check a vehicle file."""
    from ..linear.vehicle_system import vehicle_blocks

    cfg = load(config, overrides)
    for speed in cfg.sweep.speeds_ms:
        vehicle_blocks(cfg.vehicle, speed)
    typer.echo(f"{Path(config)}: ok ({cfg.name}; {len(cfg.sweep.speeds)} speeds)")
    for key, reason in cfg.assumptions.items():
        typer.echo(f"  assumed {key}: {reason}")
    for key, value in cfg.overrides.items():
        typer.echo(f"  from the command line {key} = {value}")
    for note in cfg.notes:
        typer.echo(f"  note: {note}")
