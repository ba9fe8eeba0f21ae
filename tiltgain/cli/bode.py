"""``tiltgain bode``: Bode data and plot of ay/ayd and ΔFz/ayd at one speed (figures 20-23)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from ..config import Override
from ..units import kmh_to_ms
from .options import ConfigArg, check_gains, check_out_first, check_speed, load, with_overrides

HELP = ("Bode diagrams of ay/ayd and ΔFz/ayd at one speed for one or more steering gains "
        "(the paper's figures 20-23). Writes bode.png and bode.csv (freq_hz, gain, ay_mag_db, "
        "ay_phase_deg, dfz_mag_db, dfz_phase_deg).\n\nExit codes: 0 done; 2 bad input; 3 "
        "model failure.")


@with_overrides("freq_range", "steer_demand", "criterion", "band", "tol_db", "k_max",
                "points_per_decade", "actuator", "set_")
def command(
    config: ConfigArg,
    speed: Annotated[float, typer.Option("--speed", metavar="KMH", help="Speed [km/h].",
                                         show_default=False)],
    gain: Annotated[Optional[list[float]], typer.Option(
        "--gain", metavar="K", help="Steering gain Kδθ [rad/rad]; repeat for several lines. "
                                    "[default: 0 and the optimiser's gain at this speed]")] = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")] = Path(
        "tiltgain-bode"),
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Write bode.csv only.")] = False,
    overrides: Any = None,
) -> None:
    """Write Bode data and plot at one speed."""
    check_speed(speed)
    check_gains(gain)
    out = check_out_first(out)
    cfg = load(config, [*overrides, Override("sweep.speeds", f"{speed!r}", "--speed")])
    from ..design.bode import bode_data, default_gains
    from ..io.staging import staged_output, write_text
    from ..io.tables import bode_csv

    v = kmh_to_ms(speed)
    gains = list(gain) if gain else list(default_gains(cfg, v))
    data = bode_data(cfg, v, gains)
    with staged_output(out) as stage:
        write_text(stage / "bode.csv", bode_csv(cfg, data))
        names = ["bode.csv"]
        if not no_plots:
            from ..io.provenance import png_metadata
            from ..plots import bode_figure, save

            law = cfg.vehicle.controller.steer_demand
            save(bode_figure(data, f"{cfg.name}: {speed:g} km/h, {law} steer demand "
                                   "(shaded: criterion band)"),
                 stage / "bode.png", png_metadata(cfg, f"bode {speed:g} km/h"))
            names.append("bode.png")
    typer.echo(f"wrote {', '.join(str(out / n) for n in names)} "
               f"(gains {', '.join(f'{k:.4g}' for k in gains)})")
