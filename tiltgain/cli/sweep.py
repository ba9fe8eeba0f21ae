"""``tiltgain sweep``: the minimum steering gain at each speed, written as a look-up table."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from .exit_codes import ExitCode
from .options import (
    DESIGN,
    ConfigArg,
    NoPlotsOpt,
    QuietOpt,
    check_out_first,
    load,
    parse_formats,
    with_overrides,
)
from .report import files_written, schedule_table

HELP = ("Find the minimum steering gain Kδθ at each speed and write the look-up table.\n\n"
        "Writes schedule.csv, schedule.h (C99) and schedule.json (see --format) and, unless "
        "--no-plots, schedule.png (Kδθ against speed, the paper's figure 32) and "
        "bode_<speed>kmh.png (ay/ayd and ΔFz/ayd for Kδθ = 0 and the chosen gain, figures "
        "22-23). All outputs appear together or not at all.\n\nExit codes: 0 done; 1 with "
        "--strict when a speed is infeasible; 2 bad input; 3 model failure.")


@with_overrides(*DESIGN)
def command(
    config: ConfigArg,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created if "
                                      "needed; replaced as a whole when the run succeeds).")
         ] = Path("tiltgain-out"),
    formats: Annotated[Optional[list[str]], typer.Option(
        "--format", "-f", metavar="csv,h,json",
        help="Tables to write: csv, h (C99 header), json; repeat or separate with commas. "
             "[default: all three]")] = None,
    no_plots: NoPlotsOpt = False,
    strict: Annotated[bool, typer.Option(
        "--strict", help="Exit with code 1 when any speed is infeasible.")] = False,
    quiet: QuietOpt = False,
    overrides: Any = None,
) -> None:
    """Run the sweep and write the tables and plots."""
    from ..io.tables import FILE_NAMES, FORMATS, WRITERS

    chosen = parse_formats(formats, FORMATS)
    out = check_out_first(out)
    cfg = load(config, overrides)
    from ..design.sweep import sweep
    from ..io.staging import staged_output, write_text

    schedule = sweep(cfg)
    written = []
    with staged_output(out) as stage:
        for fmt in chosen:
            write_text(stage / FILE_NAMES[fmt], WRITERS[fmt](schedule))
            written.append(FILE_NAMES[fmt])
        if not no_plots:
            written += _plots(schedule, stage)
    if not quiet:
        typer.echo(schedule_table(schedule))
        for report in schedule.reports:
            typer.echo(f"note: {report}", err=True)
        typer.echo(f"wrote {files_written(out, written)}")
    if strict and not schedule.all_ok:
        bad = sum(r.status != "ok" for r in schedule.rows)
        typer.echo(f"tiltgain: --strict: {bad} of {len(schedule.rows)} speeds are infeasible",
                   err=True)
        raise typer.Exit(ExitCode.NOT_MET)


def _plots(schedule: Any, stage: Path) -> list[str]:
    """schedule.png and one Bode plot per speed, into ``stage``."""
    from ..design.bode import bode_data
    from ..io.tables import bode_plot_name
    from ..plots import bode_figures, save, schedule_figure

    save(schedule_figure(schedule), stage / "schedule.png")
    names = ["schedule.png"]
    items = ((bode_data(schedule.config, row.speed_ms, (0.0, row.K_dtheta)),
              f"{row.speed_kmh:g} km/h: DTC and the scheduled gain ({row.status}); "
              "shaded: criterion band") for row in schedule.rows)
    for row, fig in zip(schedule.rows, bode_figures(items), strict=True):
        name = bode_plot_name(row.speed_ms)
        save(fig, stage / name)
        names.append(name)
    return names
