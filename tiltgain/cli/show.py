"""``tiltgain show``: the resolved vehicle file, every value with where it came from."""

from __future__ import annotations

from typing import Any

import typer

from .options import DESIGN, ConfigArg, with_overrides

HELP = ("Print the resolved vehicle file: the file with every base it extends merged in, each "
        "value with the file and line it came from (or the option that set it) and 'assumed' "
        "for the values the files mark as not in Table 1. The output is itself a valid vehicle "
        "file with the same digest (with --set or other overrides: the digest of the values "
        "used, the run's resolved digest, which the header names).\n\nExit codes: 0 done; "
        "2 bad input.")


@with_overrides(*DESIGN)
def command(config: ConfigArg, overrides: Any = None) -> None:
    """Print the resolved vehicle file."""
    from ..io.resolved_file import resolved_vehicle_text
    from ..io.vehicle_file import load_config, read_vehicle_file

    cfg = load_config(config, overrides)
    typer.echo(resolved_vehicle_text(read_vehicle_file(config), cfg), nl=False)
