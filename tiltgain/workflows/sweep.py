"""The sweep written out: the schedule of a vehicle file as look-up tables and plots.

:func:`write_sweep` is what ``tiltgain sweep`` runs: the vehicle file validated, the schedule
designed (the sweep, or with a study file the robust schedule over its vehicles), then every
table format asked for, the robust tables and the plots, published together into one output
folder (:func:`tiltgain.io.staging.staged_output`). A schedule that leaves rows undecided is
not written at all.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ..config import Config, Override
from ..design.sweep import Schedule
from ..errors import ConfigError
from ..io.formats.provenance import TableSettings, default_c_prefix
from ..io.formats.tables import DEFAULT_FORMATS, check_rows, outputs
from ..io.inputs.vehicle_file import load_config
from ..io.staging import check_out, staged_output, write_text
from .arguments import check_count
from .progress import ProgressCallback

if TYPE_CHECKING:   # a sweep without --robust needs neither the robust design nor sampling
    from ..design.robust import Robust
    from ..design.sampling import StudySpec
    from ..plots.worker import InProcessPlotter, PlotWorker

__all__ = ["SweepRun", "design_schedule", "robust_over_vehicles", "write_sweep",
           "DEFAULT_BODE_PLOTS", "bode_rows"]

DEFAULT_BODE_PLOTS = 13
"""Most Bode plots ``tiltgain sweep`` draws by default (``--bode N``; ``--bode all``: one
per speed): the speeds are spread over the table (:func:`bode_rows`)."""


def bode_rows(n_rows: int, most: int | None) -> list[int]:
    """The rows a sweep draws a Bode plot for: all when ``most`` is None or at least
    ``n_rows``, else ``most`` rows spread evenly over the table, the first and the last among
    them (0 draws none)."""
    if most is None or most >= n_rows:
        return list(range(n_rows))
    if most <= 0:
        return []
    if most == 1:
        return [0]
    return sorted({round(k * (n_rows - 1) / (most - 1)) for k in range(most)})


@dataclass(frozen=True)
class SweepRun:
    """What :func:`write_sweep` did.

    Attributes
    ----------
    schedule : Schedule
        The schedule (the robust one with ``robust_study``).
    robust : Robust or None
        The robust design, with the vehicle that limits each speed.
    out : Path
        The output folder.
    written : tuple of str
        The names of the files written, in order; empty when the schedule leaves rows
        undecided (``schedule.undecided``): then nothing is written.
    bode_speeds : tuple of float
        The speeds [km/h] that have a Bode plot (empty without plots).
    """

    schedule: Schedule
    robust: Robust | None
    out: Path
    written: tuple[str, ...]
    bode_speeds: tuple[float, ...] = ()


def design_schedule(config: Config, robust_study: str | Path | StudySpec | None = None, *,
                    check_step_kmh: float = 1.0, refine: bool = False,
                    max_rows: int = 64, progress: ProgressCallback | None = None,
                    ) -> tuple[Schedule, Robust | None]:
    """The schedule a command writes or checks: the sweep, or the robust one over a study.

    Parameters
    ----------
    config : Config
    robust_study : str, Path or StudySpec, optional
        A study file (or one read with ``config`` as its base): design one gain per speed
        that meets the criterion for the vehicle and every vehicle the study samples
        (:func:`tiltgain.design.robust.robust_schedule`).
    check_step_kmh, refine, max_rows
        The check between breakpoints of :func:`tiltgain.design.sweep.sweep` (not used with
        ``robust_study``; ``refine`` is refused there).
    progress : callable, optional
        Called before each speed of a robust design (``"robust: 30 km/h, 1025 vehicles"``);
        a sweep is one pass.

    Returns
    -------
    (Schedule, Robust or None)
    """
    if robust_study is not None:
        from ..design.sampling import StudySpec
        from ..io.inputs.study_file import load_study

        if refine:
            raise ConfigError("--refine", "", "is not available with --robust: a robust "
                              "schedule decides its rows over the study's vehicles at the "
                              "table's speeds only (give more of them with --speeds)")

        def each(step: int, total: int, what: str) -> None:
            if progress is not None:
                progress(step, total, f"robust schedule: {what}")

        spec = (robust_study if isinstance(robust_study, StudySpec)
                else load_study(robust_study, base=config))
        rb = robust_over_vehicles(config, spec, progress=each if progress is not None else None)
        return rb.schedule, rb
    from ..design.sweep import sweep

    return sweep(config, check_step_kmh=check_step_kmh, refine=refine, max_rows=max_rows), None


def robust_over_vehicles(config: Config, spec: StudySpec,
                         progress: ProgressCallback | None = None) -> Robust:
    """The robust schedule over the nominal vehicle and every sampled one that is a vehicle.

    A sample that fails a cross-check of the vehicle file
    (:func:`~tiltgain.design.sampling.sample_checks`) is not a vehicle: it is left out of the
    common gain, and a note in the schedule's reports counts them by check and names the
    first. The limiting vehicles keep their numbers in the study (0 the nominal one, i the
    sample i − 1).
    """
    import dataclasses

    import numpy as np

    from ..design.robust import robust_schedule
    from ..design.sampling import sample, sample_checks
    from ..vehicle_checks import CROSS_CHECKS

    samples = sample(spec)
    failed = sample_checks(spec, samples)
    kept = np.flatnonzero(failed < 0)
    if kept.size == samples.size:
        return robust_schedule(config, spec, samples, progress=progress)
    subset = dataclasses.replace(samples, values=samples.values[kept],
                                 variant=samples.variant[kept],
                                 labels=tuple(samples.labels[i] for i in kept.tolist()))
    rb = robust_schedule(config, spec, subset, progress=progress)
    rows = tuple(dataclasses.replace(r, limiting_vehicle=int(kept[r.limiting_vehicle - 1]) + 1)
                 if r.limiting_vehicle > 0 else r for r in rb.rows)
    counts = np.bincount(failed[failed >= 0].astype(np.intp), minlength=len(CROSS_CHECKS))
    which = ", ".join(f"{c.name} {n}" for c, n in zip(CROSS_CHECKS, counts.tolist(),
                                                      strict=True) if n)
    first = int(np.flatnonzero(failed >= 0)[0])
    note = (f"{samples.size - kept.size} of {samples.size} sampled vehicles fail a cross-check "
            f"of the vehicle file ({which}; first: vehicle {first + 1}, "
            f"{CROSS_CHECKS[failed[first]].key}): they are not vehicles and are left out of "
            "the robust schedule")
    schedule = dataclasses.replace(rb.schedule, reports=(note, *rb.schedule.reports))
    left_out = tuple((c.name, n) for c, n in zip(CROSS_CHECKS, counts.tolist(), strict=True)
                     if n)
    return dataclasses.replace(rb, schedule=schedule, rows=rows, n_vehicles=kept.size + 1,
                               left_out=left_out)


def write_sweep(config: str | Path, out: str | Path, *, overrides: Sequence[Override] = (),
                formats: Sequence[str] = DEFAULT_FORMATS, plots: bool = True,
                check_step_kmh: float = 1.0, refine: bool = False, max_rows: int = 64,
                c_prefix: str | None = None, cal_prefix: str | None = None,
                nan_row: str = "highest", robust_study: str | Path | None = None,
                bode_plots: int | None = DEFAULT_BODE_PLOTS,
                progress: ProgressCallback | None = None,
                report: bool = False,
                plotter: PlotWorker | InProcessPlotter | None = None) -> SweepRun:
    """Sweep a vehicle file and write its look-up tables and plots into ``out``.

    Parameters
    ----------
    config : str or Path
        The vehicle file.
    out : str or Path
        The output folder, checked before anything is computed and replaced as a whole;
        refused when it holds a file the run reads (the vehicle file or a base of its
        ``extends:`` chain, the study file or a file it names).
    overrides : sequence of Override
        Values replacing the file's.
    formats : sequence of str, or str
        Table formats (:data:`tiltgain.io.formats.tables.FORMATS`), in the order written; a
        plain string is one format (``"csv"``).
    plots : bool
        Write schedule.png and the Bode plots.
    check_step_kmh, refine, max_rows
        The check between breakpoints (:func:`tiltgain.design.sweep.sweep`).
    c_prefix : str, optional
        Prefix of every C identifier, macro and include guard; by default from the vehicle
        file's name (:func:`tiltgain.io.formats.provenance.default_c_prefix`).
    cal_prefix : str, optional
        Prefix of the names in the calibration files (DCM, CDFX, A2L); by default
        ``c_prefix``, so that they are the C symbols.
    nan_row : {"highest", "lowest"}
        Row of a NaN speed in the C outputs.
    robust_study : str or Path, optional
        A study file: write the robust schedule over its vehicles, and robust.csv/.json.
    bode_plots : int or None
        Most Bode plots (``bode_<speed>kmh.png``), spread over the speeds
        (:func:`bode_rows`); None: one per speed.
    progress : callable, optional
        Called as the work goes on: ``progress(1, 2, "designing ...")``, then (with plots)
        ``progress(2, 2, "drawing ...")``; a robust design also per speed.
    report : bool
        Also write report.html and report.md (:mod:`tiltgain.workflows.report`), made from
        the files of the folder as published (schedule.json's text where ``formats`` has no
        json).
    plotter : PlotWorker or InProcessPlotter, optional
        What draws the plots (with ``plots``): drawing processes the caller started
        (``tiltgain.plots.worker.plot_worker(2)``), e.g. before its own imports, so that they
        import matplotlib while the caller's imports and the sweep run; closed on return, as
        one started here is. By default they are started here, once ``out`` is checked.

    Raises
    ------
    TiltgainError
        ConfigError or OutputError (bad input, nothing written), ModelError (a model
        failure, nothing written).
    """
    try:
        if plotter is not None and not plots:
            raise ConfigError("plotter", "", "is given with plots=False (no figures to draw)")
        formats = (formats,) if isinstance(formats, str) else tuple(formats)  # "csv": one
        if bode_plots is not None:
            check_count(bode_plots, "bode_plots", 0)
        cfg, study, out = _read_inputs(config, out, overrides, formats, check_step_kmh,
                                       max_rows, c_prefix, cal_prefix, nan_row, robust_study)
        if plots and plotter is None:
            plotter = _start_plotter(2)   # imports matplotlib while the sweep runs
        return _write_sweep(cfg, out, formats, plotter, check_step_kmh, refine, max_rows,
                            c_prefix, cal_prefix, nan_row, study, bode_plots, progress, report)
    finally:
        if plotter is not None:
            plotter.close()


def _read_inputs(config: str | Path, out: str | Path, overrides: Sequence[Override],
                 formats: tuple[str, ...], check_step_kmh: float, max_rows: int,
                 c_prefix: str | None, cal_prefix: str | None, nan_row: str,
                 robust_study: str | Path | None) -> tuple[Config, StudySpec | None, Path]:
    """The settings checked, the vehicle file and the study read, ``out`` checked."""
    from ..io.formats.provenance import check_settings

    check_settings(formats=formats, check_step_kmh=check_step_kmh,
                   max_rows=max_rows, c_prefix=c_prefix, cal_prefix=cal_prefix, nan_row=nan_row)
    cfg = load_config(config, overrides)
    study = None
    if robust_study is not None:
        from ..io.inputs.study_file import load_study, study_files

        study = load_study(robust_study, base=cfg)
    out = check_out(out, reads=(*cfg.files("CONFIG"),
                                *(study_files(study, "--robust") if study else ())))
    return cfg, study, out


def _start_plotter(processes: int) -> PlotWorker | InProcessPlotter:
    """Children that import matplotlib and draw while this process computes
    (:mod:`tiltgain.plots.worker`)."""
    from ..plots.worker import plot_worker

    return plot_worker(processes)


def _write_sweep(cfg: Config, out: Path, formats: Sequence[str],
                 plotter: PlotWorker | InProcessPlotter | None,
                 check_step_kmh: float, refine: bool, max_rows: int, c_prefix: str | None,
                 cal_prefix: str | None, nan_row: str,
                 robust_study: StudySpec | None, bode_plots: int | None = DEFAULT_BODE_PLOTS,
                 progress: ProgressCallback | None = None,
                 report: bool = False) -> SweepRun:
    """:func:`write_sweep` once the vehicle file and the study are read, ``out`` is checked
    and the drawing children started."""
    check_rows(formats, cfg.sweep.speeds)
    steps = 2 if plotter is not None else 1
    if progress is not None and robust_study is None:
        progress(1, steps, f"designing the schedule at {len(cfg.sweep.speeds_ms)} speeds")
    schedule, rb = design_schedule(cfg, robust_study, check_step_kmh=check_step_kmh,
                                   refine=refine, max_rows=max_rows, progress=progress)
    if schedule.undecided:
        return SweepRun(schedule, rb, out, ())
    written: list[str] = []
    c_prefix = c_prefix or default_c_prefix(cfg.source)
    settings = TableSettings(formats=tuple(formats), check_step_kmh=float(check_step_kmh),
                             refine=refine, max_rows=max_rows, nan_row=nan_row,
                             c_prefix=c_prefix, cal_prefix=cal_prefix or c_prefix,
                             robust_study_sha256=None if rb is None else rb.study_digest)
    with staged_output(out, None if plotter is None else plotter.close) as stage:
        files = [file for fmt in formats for file in outputs(schedule, fmt, settings)]
        if rb is not None:
            from ..io.reports.robust_tables import robust_outputs

            files += robust_outputs(rb)
        for name, text in files:
            write_text(stage / name, text)
            written.append(name)
        chosen: list[int] = []
        if plotter is not None:
            chosen = bode_rows(len(schedule.rows), bode_plots)
            if progress is not None:
                progress(steps, steps, f"drawing schedule.png and {len(chosen)} Bode plots")
            written += _plots(schedule, stage, plotter, chosen)
        if report:
            from .report import report_files

            texts = {name: text for fmt in ("json", "csv") if fmt not in formats
                     for name, text in outputs(schedule, fmt, settings)
                     if isinstance(text, str)}
            for name, text in report_files(stage, texts):
                write_text(stage / name, text)
                written.append(name)
    return SweepRun(schedule, rb, out, tuple(written),
                    tuple(schedule.rows[i].speed_kmh for i in chosen))


def _plots(schedule: Schedule, stage: Path, plotter: PlotWorker | InProcessPlotter,
           chosen: Sequence[int]) -> list[str]:
    """schedule.png and the Bode plots of the rows ``chosen``, into ``stage``, drawn by
    ``plotter``'s children; waits for every file. Every Bode plot has the axis limits of all
    the speeds, whichever are drawn."""
    from ..design.bode import bode_data, with_dtc
    from ..io.formats.provenance import png_metadata
    from ..io.reports.bode_table import bode_plot_name
    from ..plots import submit_sweep_figures
    from ..plots.schedule import servo_text

    cfg = schedule.config
    names = ["schedule.png"]
    law = cfg.vehicle.controller.steer_demand
    items = [(with_dtc(cfg, bode_data(cfg, row.speed_ms, (0.0, row.K_dtheta))),
              f"{row.speed_kmh:g} km/h ({row.status})") for row in schedule.rows]
    targets: list[tuple[str | Path, dict[str, str] | None] | None] = []
    for i, row in enumerate(schedule.rows):
        if i not in chosen:
            targets.append(None)
            continue
        name = bode_plot_name(row.speed_ms)
        targets.append((stage / name, png_metadata(cfg, f"bode {row.speed_kmh:g} km/h")))
        names.append(name)
    submit_sweep_figures(plotter, schedule, (stage / "schedule.png",
                                             png_metadata(cfg, "schedule")),
                         items, targets, f"DTC and the scheduled gain, {law} steer demand, "
                                         f"{servo_text(cfg.vehicle.hydraulics.actuator)}; shaded: "
                                         "criterion band")
    plotter.finish()
    return names
