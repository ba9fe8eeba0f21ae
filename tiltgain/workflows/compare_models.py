"""The paper's section 5 written out: three chirps through the linear and non-linear models.

:func:`write_model_comparison` is what ``tiltgain compare-models`` runs: the chirps (±45° at
the steering wheel, ±10° of tilt demand, and the two combined under DTC) through both models
at one speed (:func:`tiltgain.nonlinear.compare.compare_models`), then chirps.csv, fit.json
and the overlay plots published together.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import Config, Override
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from ..nonlinear.compare import ChirpComparison, ModelComparison
from ..units import deg_to_rad
from .arguments import check_chirps, check_speed, check_time_limit
from .progress import ProgressCallback

if TYPE_CHECKING:
    from ..plots.worker import InProcessPlotter, PlotWorker

__all__ = ["ModelComparisonRun", "write_model_comparison", "STEER_AMPLITUDE_DEG",
           "TILT_AMPLITUDE_DEG"]

STEER_AMPLITUDE_DEG = 45.0
"""Amplitude of the steering-wheel chirp at ``scale`` 1 [deg] (the paper's section 5)."""

TILT_AMPLITUDE_DEG = 10.0
"""Amplitude of the tilt-demand chirp at ``scale`` 1 [deg]."""


@dataclass(frozen=True)
class ModelComparisonRun:
    """What :func:`write_model_comparison` did: the configuration, the comparison, the output
    folder and the names of the files written."""

    config: Config
    comparison: ModelComparison
    out: Path
    written: tuple[str, ...]


def write_model_comparison(config: str | Path, speed: float, out: str | Path, *,
                           overrides: Sequence[Override] = (), f0: float = 0.1,
                           f1: float = 2.0, length: float = 10.0, scale: float = 1.0,
                           plots: bool = True, time_limit: float | None = None,
                           progress: ProgressCallback | None = None,
                           ) -> ModelComparisonRun:
    """Compare the linear and the non-linear model at ``speed`` [m/s], into ``out``.

    Parameters
    ----------
    config : str or Path
        The vehicle file.
    speed : float
        Forward speed [m/s].
    out : str or Path
        The output folder (checked first, replaced as a whole).
    overrides : sequence of Override
    f0, f1 : float
        Start and end of each chirp [Hz].
    length : float
        Duration of each chirp [s].
    scale : float
        Factor on both chirp amplitudes (45° and 10°).
    plots : bool
        Write the chirp_*.png, fit_*.png and tilt_fit.png plots too.
    time_limit : float, optional
        Longest wall-clock time of each integration [s].
    progress : callable, optional
        Called as ``progress(i, 3, "<name> chirp, both models")`` before each chirp.
    """
    speed = check_speed(speed, "speed")
    check_chirps(f0, f1, length, scale, ("f0", "f1", "length", "scale"))
    check_time_limit(time_limit, "time_limit")
    cfg = load_config(config, overrides)
    out = check_out(out, reads=cfg.files("CONFIG"))
    plotter = None
    if plots:
        from ..plots.worker import plot_worker

        plotter = plot_worker(2)  # imports matplotlib while the runs compute
    try:
        return _write_model_comparison(cfg, speed, out, f0, f1, length, scale, plotter,
                                       time_limit, progress)
    finally:
        if plotter is not None:
            plotter.close()


def _write_model_comparison(cfg: Config, speed: float, out: Path, f0: float, f1: float,
                            length: float, scale: float,
                            plotter: PlotWorker | InProcessPlotter | None,
                            time_limit: float | None,
                            progress: ProgressCallback | None = None) -> ModelComparisonRun:
    """:func:`write_model_comparison` once the vehicle file is read, ``out`` is checked and
    the drawing children started."""
    from ..io.reports.model_comparison import comparison_outputs
    from ..nonlinear.compare import compare_models
    from ..nonlinear.limits import check_run

    check_run(cfg.vehicle.nonlinear, length, source="--length")
    check_run(cfg.vehicle.nonlinear, length, max(f0, f1), source="--f0/--f1", key="")
    comparison = compare_models(cfg, speed, f0=f0, f1=f1, length=length,
                                steer_amplitude=scale * deg_to_rad(STEER_AMPLITUDE_DEG),
                                tilt_amplitude=scale * deg_to_rad(TILT_AMPLITUDE_DEG),
                                time_limit=time_limit, on_case=_chirp_plot(cfg, plotter),
                                progress=progress)
    figures = [] if plotter is None else _submit_plots(cfg, comparison, plotter)
    with staged_output(out, None if plotter is None else plotter.close) as stage:
        names = []
        for name, text in comparison_outputs(cfg, comparison):
            write_text(stage / name, text)
            names.append(name)
        if plotter is not None:
            plotter.finish(stage)          # the figures were drawn while the files were written
            names += figures
    return ModelComparisonRun(cfg, comparison, out, tuple(names))


def _chirp_plot(cfg: Config, plotter: PlotWorker | InProcessPlotter | None,
                ) -> Callable[[ChirpComparison], None] | None:
    """What draws each chirp's figure as soon as it is computed (in the first drawing
    process; the file goes into the output folder once it is staged), or None."""
    if plotter is None:
        return None
    from ..io.formats.provenance import png_metadata
    from ..plots import chirp_figure, save_figures
    from ..plots._canvas import InFolder

    meta = png_metadata(cfg)

    def submit(case: ChirpComparison) -> None:
        plotter.submit(save_figures, [(chirp_figure, (case,), InFolder(f"chirp_{case.name}.png"),
                                       meta)], True, process=0)

    return submit


def _submit_plots(cfg: Config, comparison: ModelComparison,
                  plotter: PlotWorker | InProcessPlotter) -> list[str]:
    """Send the fit figures to the second drawing process and the tilt fit to the first
    (after the chirps, which are under way), to be written into the folder given to
    ``plotter.finish``; the names of every figure."""
    from ..io.formats.provenance import png_metadata
    from ..plots import fit_figure, save_figures, tilt_fit_figure
    from ..plots._canvas import InFolder

    meta = png_metadata(cfg)
    figures: list[tuple[object, ...]] = []
    for output, label, name in (("a_y", "ay [m/s²]", "fit_ay.png"),
                                ("dF_z", "ΔFz [N]", "fit_dfz.png")):
        figures.append((fit_figure, (comparison.cases, output, label), InFolder(name), meta))
    plotter.submit(save_figures, figures, True, process=1)      # opaque RGB PNGs
    fit = comparison.tilt_fit
    tilt = (tilt_fit_figure, (comparison.case("tilt"), fit.tau_eq57, fit.tau_best, fit.fit),
            InFolder("tilt_fit.png"), meta)
    plotter.submit(save_figures, [tilt], True, process=0)       # after the chirps
    figures.append(tilt)
    return [f"chirp_{case.name}.png" for case in comparison.cases] + [
        str(f[2]) for f in figures]
