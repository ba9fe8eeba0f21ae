"""``tiltgain sensitivity``: elasticity of the scheduled gain to every vehicle parameter."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from .options import DESIGN, ConfigArg, NoPlotsOpt, QuietOpt, load, with_overrides

HELP = ("Elasticity of the scheduled gain Kδθ to every numeric vehicle parameter at every "
        "speed: the percent change of the gain per percent change of the parameter, from the "
        "exact solver by central differences at two step sizes (1e-3 reported, 1e-4 as a "
        "check; where they disagree the gain is not smooth there and the cell is listed).\n\n"
        "Writes sensitivity.csv (one row per parameter, sorted by influence, assumed values "
        "marked), sensitivity.json (both steps) and, unless --no-plots, sensitivity.png (a "
        "heat-map). A cell where a perturbed vehicle is unstable is left empty (and "
        "listed).\n\nExit codes: 0 done; 2 bad input; 3 model failure (the vehicle's "
        "linear model is unstable at a speed).")


@with_overrides(*DESIGN)
def command(
    config: ConfigArg,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created if "
                                      "needed; files in it are replaced).")] = Path(
        "tiltgain-sensitivity"),
    top: Annotated[int, typer.Option("--top", metavar="N", min=1,
                                     help="Parameters to print and plot.")] = 15,
    no_plots: NoPlotsOpt = False,
    quiet: QuietOpt = False,
    overrides: Any = None,
) -> None:
    """Compute and write the elasticities."""
    cfg = load(config, overrides)
    from ..design.sensitivity import sensitivity
    from ..io.scale_tables import sensitivity_csv, sensitivity_json
    from ..io.staging import staged_output, write_text
    from ..units import ms_to_kmh

    sens = sensitivity(cfg)
    names = ["sensitivity.csv", "sensitivity.json"]
    with staged_output(out) as stage:
        write_text(stage / names[0], sensitivity_csv(sens))
        write_text(stage / names[1], sensitivity_json(sens))
        if not no_plots:
            from ..plots import save, sensitivity_figure

            save(sensitivity_figure(sens, top=max(top, 25)), stage / "sensitivity.png")
            names.append("sensitivity.png")
    if quiet:
        return
    speeds = [ms_to_kmh(v) for v in sens.speeds]
    typer.echo(f"{cfg.name}: elasticity of K_dtheta [%/%] (* assumed value)")
    typer.echo(f"{'parameter':<24}" + "".join(f"{v:>7g}" for v in speeds))
    for p in range(min(top, len(sens.keys))):
        mark = "*" if sens.assumed[p] else " "
        typer.echo(f"{mark}{sens.keys[p]:<23}" + "".join(
            f"{(x if abs(x) >= 0.005 else 0.0):>7.2f}" for x in sens.elasticity[p]))
    zero = sum(1 for x in sens.influence if x == 0)
    typer.echo(f"({len(sens.keys) - min(top, len(sens.keys))} more in the table; {zero} "
               "parameters have no effect on the linear gain)")
    bad = sens.disagreements()
    if bad:
        where = ", ".join(f"{k} at {ms_to_kmh(v):g} km/h" for k, v, _, _ in bad[:6])
        more = f" and {len(bad) - 6} more" if len(bad) > 6 else ""
        typer.echo(f"note: the two step sizes disagree for {where}{more} (the gain is not "
                   "smooth there: its limiting frequency jumps, or the row is infeasible)",
                   err=True)
    unstable = sens.unstable_cells()
    if unstable:
        where = ", ".join(f"{k} at {ms_to_kmh(v):g} km/h" for k, v in unstable[:6])
        more = f" and {len(unstable) - 6} more" if len(unstable) > 6 else ""
        typer.echo(f"note: a perturbed vehicle's linear model is unstable for {where}{more}: "
                   "no elasticity there (left empty in the tables)", err=True)
    typer.echo(f"wrote {', '.join(str(out / n) for n in names)}")
