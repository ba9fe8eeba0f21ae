"""``tiltgain compare-models``: the paper's section 5, linear against non-linear model."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import ConfigError
from ..units import deg_to_rad, kmh_to_ms
from .options import (
    ConfigArg,
    QuietOpt,
    check_out_first,
    check_speed,
    load,
    time_limit,
    with_overrides,
)
from .report import comparison_table

HELP = ("The paper's section 5: three chirps (±45° at the steering wheel, ±10° of tilt "
        "demand, and the two combined under DTC) through the linear and the non-linear model "
        "at one speed. Writes compare.csv, fit.json (normalised RMS errors), overlay plots "
        "chirp_*.png (figures 14-19), fit_*.png, and tilt_fit.png: the non-linear tilt "
        "response against the first-order lag of eq 57 and the best-fitting one (figure 12)."
        "\n\nExit codes: 0 done; 2 bad input; 3 model or integrator failure.")


@with_overrides("steer_demand", "actuator", "set_")
def command(
    config: ConfigArg,
    speed: Annotated[float, typer.Option("--speed", metavar="KMH",
                                         help="Forward speed [km/h].")] = 30.0,
    f0: Annotated[float, typer.Option("--f0", metavar="HZ", help="Start of the sweep [Hz].")]
    = 0.1,
    f1: Annotated[float, typer.Option("--f1", metavar="HZ", help="End of the sweep [Hz].")]
    = 2.0,
    length: Annotated[float, typer.Option("--length", metavar="S",
                                          help="Duration of the sweep [s].")] = 10.0,
    scale: Annotated[float, typer.Option(
        "--scale", metavar="FACTOR", help="Multiply both chirp amplitudes (45° and 10°).")]
    = 1.0,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")] = Path(
        "tiltgain-compare"),
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the PNG plots.")] = False,
    quiet: QuietOpt = False,
    overrides: Any = None,
) -> None:
    """Compare the linear and non-linear models."""
    from ..io.manoeuvre_file import DURATION_RANGE, FREQUENCY_RANGE

    check_speed(speed)
    for name, value, bound, unit in (("--f0", f0, FREQUENCY_RANGE, "Hz"),
                                     ("--f1", f1, FREQUENCY_RANGE, "Hz"),
                                     ("--length", length, DURATION_RANGE, "s")):
        problem = bound.violation(value, unit)
        if problem:
            raise ConfigError(name, "", problem)
    if not (math.isfinite(scale) and 0.01 <= scale <= 10):
        raise ConfigError("--scale", "", f"must be in [0.01, 10], got {scale:.6g}")
    out = check_out_first(out)
    limit = time_limit()
    from ..plots.worker import plot_worker

    plotter = None if no_plots else plot_worker(2)  # import matplotlib while the runs compute
    cfg = load(config, overrides)
    from ..nonlinear.limits import check_run

    check_run(cfg.vehicle.nonlinear, length, source="--length")
    check_run(cfg.vehicle.nonlinear, length, max(f0, f1), source="--f0/--f1", key="")
    from ..io.staging import staged_output, write_text
    from ..io.tables import compare_csv, fit_json
    from ..nonlinear.compare import compare_models

    comparison = compare_models(cfg, kmh_to_ms(speed), f0=f0, f1=f1, length=length,
                                steer_amplitude=scale * deg_to_rad(45.0),
                                tilt_amplitude=scale * deg_to_rad(10.0),
                                time_limit=limit, on_case=_chirp_plot(cfg, plotter))
    with staged_output(out) as stage:
        write_text(stage / "compare.csv", compare_csv(cfg, comparison))
        write_text(stage / "fit.json", fit_json(cfg, comparison))
        names = ["compare.csv", "fit.json"]
        if plotter is not None:
            names += _plots(cfg, comparison, stage, plotter)
    if not quiet:
        typer.echo(comparison_table(cfg, comparison))
        typer.echo(f"wrote {', '.join(str(out / n) for n in names)}")


def _chirp_plot(cfg: Any, plotter: Any) -> Any:
    """What draws each chirp's figure as soon as it is computed (in the first drawing
    process; the file goes into the output folder once it is staged), or None."""
    if plotter is None:
        return None
    from ..io.provenance import png_metadata
    from ..plots import chirp_figure, save_figures
    from ..plots._canvas import InFolder

    meta = png_metadata(cfg)

    def submit(case: Any) -> None:
        plotter.submit(save_figures, [(chirp_figure, (case,), InFolder(f"chirp_{case.name}.png"),
                                       meta)], True, process=0)

    return submit


def _plots(cfg: Any, comparison: Any, stage: Path, plotter: Any) -> list[str]:
    """The fit and tilt-fit figures (the chirps' are under way), in the second drawing
    process; waits for every file."""
    from ..io.provenance import png_metadata
    from ..plots import fit_figure, save_figures, tilt_fit_figure
    from ..plots._canvas import InFolder

    meta = png_metadata(cfg)
    figures: list[Any] = []
    for output, label, name in (("a_y", "ay [m/s²]", "fit_ay.png"),
                                ("dF_z", "ΔFz [N]", "fit_dfz.png")):
        figures.append((fit_figure, (comparison.cases, output, label), InFolder(name), meta))
    plotter.submit(save_figures, figures, True, process=1)      # opaque RGB PNGs
    fit = comparison.tilt_fit
    tilt = (tilt_fit_figure, (comparison.case("tilt"), fit.tau_eq57, fit.tau_best, fit.fit),
            InFolder("tilt_fit.png"), meta)
    plotter.submit(save_figures, [tilt], True, process=0)       # after the chirps
    figures.append(tilt)
    plotter.finish(stage)
    return [f"chirp_{case.name}.png" for case in comparison.cases] + [
        str(name) for _, _, name, _ in figures]
