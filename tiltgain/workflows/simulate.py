"""A manoeuvre through the non-linear model, over a schedule and fixed gains, written out.

:func:`write_simulation` is what ``tiltgain simulate`` runs: the vehicle and manoeuvre files
read and bounded, the schedule read back and matched to the vehicle (its digest), one run per
controller setting (the schedule's gains at the speed, then each fixed gain), the metrics of
each run, and timeseries.csv, metrics.json and simulation.png published together.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import Config, Override
from ..errors import ConfigError
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from ..linear.controller import GainTable
from ..nonlinear.manoeuvre import Manoeuvre
from ..nonlinear.metrics import Metrics
from ..nonlinear.trajectory import Trajectory
from ..units import ms_to_kmh
from .arguments import (
    check_gains,
    check_gains_given,
    check_simulation_scale,
    check_speed,
    check_time_limit,
)
from .progress import ProgressCallback

if TYPE_CHECKING:
    from ..plots.worker import InProcessPlotter, PlotWorker

__all__ = ["SimulationRun", "write_simulation"]


@dataclass(frozen=True)
class SimulationRun:
    """What :func:`write_simulation` did.

    Attributes
    ----------
    config : Config
    manoeuvre : Manoeuvre
        As run (scaled).
    speed : float
        Forward speed [m/s].
    table : GainTable or None
        The schedule read back, if one was given.
    runs : tuple of Trajectory
        One per setting: the schedule's first, then each fixed gain.
    metrics : tuple of Metrics
        One per run.
    out : Path
    written : tuple of str
    """

    config: Config
    manoeuvre: Manoeuvre
    speed: float
    table: GainTable | None
    runs: tuple[Trajectory, ...]
    metrics: tuple[Metrics, ...]
    out: Path
    written: tuple[str, ...]


def write_simulation(config: str | Path, manoeuvre: str | Path, speed: float,
                     out: str | Path, *, overrides: Sequence[Override] = (),
                     gains: Sequence[float] = (), schedule: str | Path | None = None,
                     ignore_digest: bool = False, scale: float = 1.0, plots: bool = True,
                     time_limit: float | None = None,
                     progress: ProgressCallback | None = None,
                     engine: str = "auto") -> SimulationRun:
    """Run a manoeuvre file through the non-linear model for each setting, into ``out``.

    Parameters
    ----------
    config : str or Path
        The vehicle file.
    manoeuvre : str or Path
        The manoeuvre file.
    speed : float
        Forward speed [m/s], held constant.
    out : str or Path
        The output folder (checked first, replaced as a whole).
    overrides : sequence of Override
    gains : sequence of float
        Fixed steering gains Kδθ [rad/rad]; Kδd and Kθd follow the steer demand law.
    schedule : str or Path, optional
        A schedule.csv written by ``tiltgain sweep``, interpolated at ``speed``.
    ignore_digest : bool
        Use a schedule made for another vehicle.
    scale : float
        Factor on the manoeuvre's amplitude (negative: the other way).
    plots : bool
        Write simulation.png too.
    time_limit : float, optional
        Longest wall-clock time of each integration [s].
    progress : callable, optional
        Called as ``progress(i, n, "simulating <setting>")`` before each run.
    engine : {"auto", "python", "compiled"}
        The integrator (:func:`~tiltgain.nonlinear.engine.choose_engine` for the runs); the
        results are the same, bit for bit.
    """
    from ..nonlinear.engine import ENGINES

    if engine not in ENGINES:
        raise ConfigError("--engine", "", f"must be one of {', '.join(ENGINES)}, got "
                                          f"{engine!r:.40}")
    speed = check_speed(speed, "speed")
    gains = check_gains(gains, "gains")
    check_gains_given(gains, schedule, ("gains", "schedule=PATH and/or gains=[K, ...]"))
    check_simulation_scale(scale, "scale")
    check_time_limit(time_limit, "time_limit")
    cfg = load_config(config, overrides)
    out = check_out(out, reads=(*cfg.files("CONFIG"), ("MANOEUVRE", manoeuvre),
                                ("--schedule", schedule)))
    plotter = None
    if plots:
        from ..plots.worker import plot_worker

        plotter = plot_worker()   # imports matplotlib while the run computes
    try:
        return _write_simulation(cfg, manoeuvre, speed, out, gains, schedule, ignore_digest,
                                 scale, plotter, time_limit, progress, engine)
    finally:
        if plotter is not None:
            plotter.close()


def _write_simulation(cfg: Config, manoeuvre: str | Path, speed: float, out: Path,
                      gains: Sequence[float],
                      schedule: str | Path | None, ignore_digest: bool, scale: float,
                      plotter: PlotWorker | InProcessPlotter | None,
                      time_limit: float | None,
                      progress: ProgressCallback | None = None,
                      engine: str = "auto") -> SimulationRun:
    """:func:`write_simulation` once the vehicle file is read, ``out`` is checked and the
    drawing child started."""
    from ..io.inputs.manoeuvre_file import check_scaled, load_manoeuvre
    from ..io.inputs.schedule_file import check_digest, read_schedule_csv
    from ..io.reports.simulation_files import simulation_outputs
    from ..nonlinear.limits import check_run
    from ..nonlinear.metrics import manoeuvre_metrics
    from ..nonlinear.runs import controller_settings, run_manoeuvre

    man = load_manoeuvre(manoeuvre)
    check_run(cfg.vehicle.nonlinear, man.duration, man.max_frequency(), man.source)
    if scale != 1.0:
        check_scaled(man, scale, "--scale")
        man = man.scaled(scale)
    table = read_schedule_csv(schedule) if schedule is not None else None
    if table is not None and not ignore_digest:
        check_digest(table, cfg, cfg.source)
    settings = controller_settings(cfg, speed, gains, table)
    from ..nonlinear.engine import choose_engine

    engine = choose_engine(engine, len(settings), "--engine")
    runs = run_manoeuvre(cfg, man, speed, settings, time_limit=time_limit, progress=progress,
                         engine=engine)
    metrics = [manoeuvre_metrics(run, man) for run in runs]
    if plotter is not None:         # drawn while the files are written
        from ..io.formats.provenance import png_metadata
        from ..plots import save_figures, simulation_figure
        from ..plots._canvas import InFolder

        law = cfg.vehicle.controller.steer_demand
        title = (f"{cfg.name}\n{man.name}, {ms_to_kmh(speed):g} km/h; --gain runs: {law} "
                 "steer demand")
        plotter.submit(save_figures, [(simulation_figure, (runs, title),
                                       InFolder("simulation.png"),
                                       png_metadata(cfg, "simulation"))],
                       True)                 # opaque RGB PNG
    with staged_output(out, None if plotter is None else plotter.close) as stage:
        names = []
        for name, text in simulation_outputs(cfg, man, speed, runs, table, metrics):
            write_text(stage / name, text)
            names.append(name)
        if plotter is not None:
            plotter.finish(stage)
            names.append("simulation.png")
    return SimulationRun(cfg, man, speed, table, tuple(runs), tuple(metrics), out,
                         tuple(names))
