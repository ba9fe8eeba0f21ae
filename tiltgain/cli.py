"""The ``tiltgain`` command line: a thin typer layer over the package's functions.

Every command loads the vehicle file (with the command-line overrides), calls the same
functions the Python API offers and writes through :mod:`tiltgain.writers`. A
:class:`~tiltgain.errors.TiltgainError` anywhere becomes one line on standard error and exit
code 2. Heavy packages (numpy, scipy, control, matplotlib) are imported inside the commands
so that ``tiltgain --help`` stays fast.
"""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from . import __version__
from .errors import TiltgainError
from .params import ACTUATOR_MODELS, CRITERIA, STEER_DEMAND_LAWS

app = typer.Typer(
    name="tiltgain",
    help="Gain scheduling of the combined steer-tilt controller (SDTC) of a narrow tilting "
         "vehicle, after Berote, Darling & Plummer (2011). A YAML vehicle file feeds the "
         "paper's linear model; `sweep` finds at each speed the smallest steering gain "
         "Kδθ that keeps |ay/ayd| from rising and writes it as a look-up table.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: units in [brackets] are text, not rich markup
    context_settings={"help_option_names": ["-h", "--help"]},
)

EXIT_INFEASIBLE = 1
EXIT_BAD_INPUT = 2


def _fail(message: str) -> None:
    typer.echo(f"tiltgain: error: {message}", err=True)
    raise typer.Exit(EXIT_BAD_INPUT)


def _domain_errors(func):
    """Turn the domain exception into one line and exit code 2 (no traceback)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except TiltgainError as exc:
            _fail(str(exc))
        except KeyboardInterrupt:
            typer.echo("tiltgain: interrupted; no output was written", err=True)
            raise typer.Exit(130) from None

    return wrapper


def _version(value: bool) -> None:
    if value:
        typer.echo(f"tiltgain {__version__}")
        raise typer.Exit()


@app.callback()
def main(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """Gain scheduling of the SDTC tilt controller (Berote, Darling & Plummer 2011)."""


# Options shared by the commands. Each one overrides one key of the vehicle file.
ConfigArg = Annotated[Path, typer.Argument(
    metavar="CONFIG", help="Vehicle file (YAML), e.g. configs/clever.yaml.", show_default=False)]
SetOpt = Annotated[Optional[list[str]], typer.Option(
    "--set", metavar="KEY=VALUE",
    help="Replace one value of the vehicle file, e.g. --set lateral.sigma_f=0.3 (the key's "
         "unit is implied). Repeatable.")]
SteerOpt = Annotated[Optional[str], typer.Option(
    "--steer-demand", metavar="|".join(STEER_DEMAND_LAWS),
    help="Steer demand law: 'kinematic' is the paper's eq 6 (δd = L·ayd/V²); 'compensated' "
         "makes the steady-state ay equal ayd at every speed. [default: from the file]")]
CriterionOpt = Annotated[Optional[str], typer.Option(
    "--criterion", metavar="|".join(CRITERIA),
    help="What |ay/ayd| must do over the band: 'no-rise' never above its steady-state "
         "value, 'monotone' never increase with frequency, 'below-demand' never above "
         "0 dB. [default: from the file]")]
BandOpt = Annotated[Optional[tuple[float, float]], typer.Option(
    "--band", metavar="FMIN FMAX",
    help="Frequency band of the criterion [Hz], e.g. --band 0.01 2. [default: from the file]")]
SpeedsOpt = Annotated[Optional[str], typer.Option(
    "--speeds", metavar="START:STOP:STEP|V1,V2,...",
    help="Speeds of the table [km/h], e.g. 10:120:10 or 30,60,90. [default: from the file]")]
TolOpt = Annotated[Optional[float], typer.Option(
    "--tol-db", metavar="DB",
    help="How far |ay/ayd| may exceed the criterion [dB]. [default: from the file]")]
KMaxOpt = Annotated[Optional[float], typer.Option(
    "--k-max", metavar="K",
    help="Largest steering gain the optimiser may choose [rad/rad]. [default: from the file]")]
DensityOpt = Annotated[Optional[int], typer.Option(
    "--points-per-decade", metavar="N",
    help="Density of the log-spaced frequency grid. [default: from the file]")]
ActuatorOpt = Annotated[Optional[str], typer.Option(
    "--actuator", metavar="|".join(ACTUATOR_MODELS),
    help="Tilt loop model: 'first-order' lag of eq 57 or the 'full' hydraulics of eq 56. "
         "[default: from the file]")]


QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]


def _load(config: Path, sets: Optional[list[str]], **options):
    """Load the vehicle file with ``--set`` values and the named options as overrides."""
    from .config import Override, load_config, parse_set_option

    keys = {"steer_demand": ("controller.steer_demand", "--steer-demand"),
            "criterion": ("sweep.criterion", "--criterion"),
            "band": ("sweep.band", "--band"),
            "speeds": ("sweep.speeds", "--speeds"),
            "tol_db": ("sweep.tol", "--tol-db"),
            "k_max": ("sweep.k_max", "--k-max"),
            "points_per_decade": ("sweep.points_per_decade", "--points-per-decade"),
            "actuator": ("model.actuator", "--actuator"),
            "freq_range": ("sweep.plot_band", "--freq-range")}
    overrides = [parse_set_option(text) for text in sets or []]
    for name, value in options.items():
        if value is not None:
            key, flag = keys[name]
            overrides.append(Override(key, list(value) if isinstance(value, tuple) else value,
                                      flag))
    return load_config(config, overrides)


def _formats(values: Optional[list[str]]) -> list[str]:
    from .writers import FORMATS

    if not values:
        return list(FORMATS)
    chosen = []
    for value in values:
        for item in value.split(","):
            item = item.strip().lower()
            if item not in FORMATS:
                raise TiltgainError(f"--format: unknown format '{item}' "
                                    f"(choose from {', '.join(FORMATS)})")
            if item not in chosen:
                chosen.append(item)
    return chosen


@app.command(help="Check a vehicle file and stop: every key present, known, typed, finite and "
                  "physical, and the linear model stable at every speed of the sweep. Prints "
                  "the assumed values with their reasons. Exit code 2 names the file, key and "
                  "problem.")
@_domain_errors
def validate(config: ConfigArg, set_: SetOpt = None) -> None:
    """Check a vehicle file."""
    from .vehicle_system import vehicle_blocks

    cfg = _load(config, set_)
    for speed in cfg.sweep.speeds_ms:
        vehicle_blocks(cfg.vehicle, speed)
    typer.echo(f"{config}: ok ({cfg.name}; {len(cfg.sweep.speeds)} speeds)")
    for key, reason in cfg.assumptions.items():
        typer.echo(f"  assumed {key}: {reason}")
    for key, value in cfg.overrides.items():
        typer.echo(f"  from the command line {key} = {value}")
    for note in cfg.notes:
        typer.echo(f"  note: {note}")


@app.command(help="Find the minimum steering gain Kδθ at each speed and write the look-up "
                  "table.\n\nWrites schedule.csv, schedule.h (C99) and schedule.json (see "
                  "--format) and, unless --no-plots, schedule.png (Kδθ against speed, the "
                  "paper's figure 32) and bode_<speed>kmh.png (ay/ayd and ΔFz/ayd for Kδθ = 0 "
                  "and the chosen gain, figures 22-23). All outputs appear together or not at "
                  "all.\n\nExit codes: 0 done; 1 with --strict when a speed is infeasible; 2 "
                  "bad input.")
@_domain_errors
def sweep(
    config: ConfigArg,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory (created if "
                                      "needed; files in it are replaced).")] = Path("tiltgain-out"),
    formats: Annotated[Optional[list[str]], typer.Option(
        "--format", "-f", metavar="csv,h,json",
        help="Tables to write: csv, h (C99 header), json; repeat or separate with commas. "
             "[default: all three]")] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the PNG plots.")] = False,
    strict: Annotated[bool, typer.Option(
        "--strict", help="Exit with code 1 when any speed is infeasible.")] = False,
    quiet: QuietOpt = False,
    steer_demand: SteerOpt = None,
    criterion: CriterionOpt = None,
    band: BandOpt = None,
    speeds: SpeedsOpt = None,
    tol_db: TolOpt = None,
    k_max: KMaxOpt = None,
    points_per_decade: DensityOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
) -> None:
    """Run the sweep and write the tables and plots."""
    chosen = _formats(formats)
    cfg = _load(config, set_, steer_demand=steer_demand, criterion=criterion, band=band,
                speeds=speeds, tol_db=tol_db, k_max=k_max, points_per_decade=points_per_decade,
                actuator=actuator)
    from .schedule import sweep as run_sweep
    from .writers import FILE_NAMES, WRITERS, staged_output, write_text

    schedule = run_sweep(cfg)
    written = []
    with staged_output(out) as stage:
        for fmt in chosen:
            write_text(stage / FILE_NAMES[fmt], WRITERS[fmt](schedule))
            written.append(FILE_NAMES[fmt])
        if not no_plots:
            written += _sweep_plots(schedule, stage)
    if not quiet:
        _print_table(schedule)
        for report in schedule.reports:
            typer.echo(f"note: {report}", err=True)
        typer.echo(f"wrote {_list_files(out, written)}")
    if strict and not schedule.all_ok:
        bad = sum(r.status != "ok" for r in schedule.rows)
        typer.echo(f"tiltgain: --strict: {bad} of {len(schedule.rows)} speeds are infeasible",
                   err=True)
        raise typer.Exit(EXIT_INFEASIBLE)


def _bode_name(speed_kmh: float) -> str:
    text = f"{speed_kmh:g}".replace(".", "p")
    return f"bode_{text.zfill(3)}kmh.png"


def _sweep_plots(schedule, stage: Path) -> list[str]:
    from .bode import bode_data
    from .plots import bode_figures, save, schedule_figure

    save(schedule_figure(schedule), stage / "schedule.png")
    names = ["schedule.png"]
    items = ((bode_data(schedule.config, row.speed_kmh, (0.0, row.K_dtheta)),
              f"{row.speed_kmh:g} km/h: DTC and the scheduled gain ({row.status}); "
              "shaded: criterion band") for row in schedule.rows)
    for row, fig in zip(schedule.rows, bode_figures(items), strict=True):
        name = _bode_name(row.speed_kmh)
        save(fig, stage / name)
        names.append(name)
    return names


def _list_files(out: Path, names: list[str]) -> str:
    bode = [n for n in names if n.startswith("bode_")]
    rest = [n for n in names if not n.startswith("bode_")]
    text = ", ".join(str(out / n) for n in rest)
    if bode:
        text += f" and {len(bode)} Bode plots {out / 'bode_*kmh.png'}"
    return text


def _print_table(schedule) -> None:
    c = schedule.config
    typer.echo(f"{c.name}: {c.sweep.criterion} criterion, {c.vehicle.controller.steer_demand} "
               f"steer demand, {c.sweep.band[0]:g}-{c.sweep.band[1]:g} Hz")
    typer.echo(f"{'speed':>7}  {'K_dtheta':>8}  {'status':<10}  {'peak |dFz/ayd| [N/(m/s^2)]':>28}")
    typer.echo(f"{'[km/h]':>7}  {'[rad/rad]':>8}  {'':<10}  {'DTC':>9} {'SDTC':>9} {'ratio':>7}")
    for r in schedule.rows:
        typer.echo(f"{r.speed_kmh:>7g}  {r.K_dtheta:>9.4f}  {r.status:<10}  "
                   f"{r.dfz_peak_dtc:>9.1f} {r.dfz_peak:>9.1f} {r.load_transfer_ratio:>7.3f}")


@app.command(help="Bode diagrams of ay/ayd and ΔFz/ayd at one speed for one or more "
                  "steering gains (the paper's figures 20-23). Writes bode.png and bode.csv "
                  "(freq_hz, gain, ay_mag_db, ay_phase_deg, dfz_mag_db, dfz_phase_deg).")
@_domain_errors
def bode(
    config: ConfigArg,
    speed: Annotated[float, typer.Option("--speed", metavar="KMH", help="Speed [km/h].",
                                         show_default=False)],
    gain: Annotated[Optional[list[float]], typer.Option(
        "--gain", metavar="K", help="Steering gain Kδθ [rad/rad]; repeat for several lines. "
                                    "[default: 0 and the optimiser's gain at this speed]")] = None,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")] = Path(
        "tiltgain-bode"),
    freq_range: Annotated[Optional[tuple[float, float]], typer.Option(
        "--freq-range", metavar="FMIN FMAX",
        help="Frequencies to plot and tabulate [Hz]. [default: sweep.plot_band of the file]")]
    = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Write bode.csv only.")] = False,
    steer_demand: SteerOpt = None,
    criterion: CriterionOpt = None,
    band: BandOpt = None,
    tol_db: TolOpt = None,
    k_max: KMaxOpt = None,
    points_per_decade: DensityOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
) -> None:
    """Write Bode data and plot at one speed."""
    if not speed > 0:
        raise TiltgainError(f"--speed: must be > 0 km/h, got {speed:g}")
    cfg = _load(config, set_, steer_demand=steer_demand, criterion=criterion, band=band,
                tol_db=tol_db, k_max=k_max, points_per_decade=points_per_decade,
                actuator=actuator, freq_range=freq_range, speeds=f"{speed!r}")
    from .bode import bode_data
    from .schedule import sweep as run_sweep
    from .writers import bode_csv, staged_output, write_text

    if gain:
        gains = list(gain)
        for k in gains:
            if not k >= 0:
                raise TiltgainError(f"--gain: must be >= 0, got {k:g}")
    else:
        gains = [0.0, run_sweep(cfg).rows[0].K_dtheta]
    data = bode_data(cfg, speed, gains)
    header = (f"tiltgain {__version__}; config sha256 {cfg.digest()}; {cfg.name}; "
              f"{speed:g} km/h; steer demand {cfg.vehicle.controller.steer_demand}")
    with staged_output(out) as stage:
        write_text(stage / "bode.csv", bode_csv(data, header))
        names = ["bode.csv"]
        if not no_plots:
            from .plots import bode_figure, save

            save(bode_figure(data, f"{cfg.name}: {speed:g} km/h (shaded: criterion band)"),
                 stage / "bode.png")
            names.append("bode.png")
    typer.echo(f"wrote {', '.join(str(out / n) for n in names)} "
               f"(gains {', '.join(f'{k:.4g}' for k in gains)})")


ManoeuvreArg = Annotated[Path, typer.Argument(
    metavar="MANOEUVRE", help="Manoeuvre file (YAML), e.g. configs/manoeuvres/step-ayd.yaml.",
    show_default=False)]
SpeedOpt = Annotated[float, typer.Option("--speed", metavar="KMH", help="Forward speed, held "
                                         "constant [km/h].", show_default=False)]


@app.command(help="Run a manoeuvre through the non-linear model (tyre and valve saturation, "
                  "wheel lift) for one or more controller settings, to check a schedule "
                  "before it goes on a vehicle.\n\nGive the gains with --schedule (the "
                  "schedule.csv of `tiltgain sweep`, interpolated at the speed) and/or "
                  "--gain K (repeatable; Kδd and Kθd then follow the steer demand law). Writes "
                  "timeseries.csv, metrics.json and simulation.png (steer, ay, tilt and inner "
                  "wheel load against time, one line per setting). A run that rolls over stops "
                  "there and says so.\n\nExit codes: 0 done; 1 with --strict when a wheel "
                  "lifted (or the vehicle rolled over); 2 bad input.")
@_domain_errors
def simulate(
    config: ConfigArg,
    manoeuvre: ManoeuvreArg,
    speed: SpeedOpt,
    schedule: Annotated[Optional[Path], typer.Option(
        "--schedule", metavar="CSV", help="schedule.csv written by `tiltgain sweep`.")] = None,
    gain: Annotated[Optional[list[float]], typer.Option(
        "--gain", metavar="K", help="Fixed steering gain Kδθ [rad/rad]; repeatable.")] = None,
    scale: Annotated[float, typer.Option(
        "--scale", metavar="FACTOR", help="Multiply the manoeuvre's amplitude (negative turns "
                                          "the other way).")] = 1.0,
    out: Annotated[Path, typer.Option("--out", "-o", help="Output directory.")] = Path(
        "tiltgain-sim"),
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip simulation.png.")] = False,
    strict: Annotated[bool, typer.Option(
        "--strict", help="Exit with code 1 when a rear wheel lifts in any run.")] = False,
    quiet: QuietOpt = False,
    steer_demand: SteerOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
) -> None:
    """Simulate a manoeuvre."""
    import math

    if not speed > 0 or not math.isfinite(speed):
        raise TiltgainError(f"--speed: must be > 0 km/h, got {speed:g}")
    if not math.isfinite(scale) or scale == 0:
        raise TiltgainError(f"--scale: must be finite and non-zero, got {scale:g}")
    if schedule is None and not gain:
        raise TiltgainError("give the gains: --schedule schedule.csv and/or --gain K")
    for k in gain or []:
        if not k >= 0 or not math.isfinite(k):
            raise TiltgainError(f"--gain: must be >= 0, got {k:g}")
    cfg = _load(config, set_, steer_demand=steer_demand, actuator=actuator)
    from .manoeuvre import load_manoeuvre
    from .metrics import Metrics, manoeuvre_metrics
    from .schedule_table import read_schedule_csv
    from .simulation import controller_settings, run_manoeuvre
    from .writers import json_text, staged_output, timeseries_csv, write_text

    man = load_manoeuvre(manoeuvre)
    if scale != 1.0:
        man = man.scaled(scale)
    table = read_schedule_csv(schedule) if schedule is not None else None
    settings = controller_settings(cfg, speed, gain or (), table)
    runs = run_manoeuvre(cfg, man, speed, settings)
    metrics = [manoeuvre_metrics(run, man) for run in runs]
    header = (f"tiltgain {__version__}; config sha256 {cfg.digest()}; {cfg.name}; manoeuvre "
              f"{man.name}; {speed:g} km/h")
    doc = {"tool": "tiltgain", "version": __version__, "config_sha256": cfg.digest(),
           "vehicle": cfg.name, "manoeuvre": man.to_dict(), "speed_kmh": speed,
           "schedule": None if table is None else {"file": table.source,
                                                   "comment": table.comment},
           "units": Metrics.units(), "runs": [m.to_dict() for m in metrics]}
    with staged_output(out) as stage:
        write_text(stage / "timeseries.csv", timeseries_csv(runs, header))
        write_text(stage / "metrics.json", json_text(doc))
        names = ["timeseries.csv", "metrics.json"]
        if not no_plots:
            from .plots import save, simulation_figure

            save(simulation_figure(runs, f"{cfg.name}\n{man.name}, {speed:g} km/h"),
                 stage / "simulation.png")
            names.append("simulation.png")
    if not quiet:
        _print_metrics(man.name, speed, metrics)
        typer.echo(f"wrote {', '.join(str(out / n) for n in names)}")
    if strict and any(m.wheel_lifted or m.rolled_over for m in metrics):
        typer.echo("tiltgain: --strict: a rear wheel lifted", err=True)
        raise typer.Exit(EXIT_INFEASIBLE)


def _print_metrics(name: str, speed: float, metrics) -> None:
    def show(x, fmt):
        return "-" if x is None else format(x, fmt)

    typer.echo(f"{name} at {speed:g} km/h")
    typer.echo(f"{'run':<28} {'peak ay':>8} {'overshoot':>9} {'min inner':>9} {'peak dFz':>8} "
               f"{'counter':>8} {'work':>6} {'supply':>6} {'lifted':>6}")
    typer.echo(f"{'':<28} {'[m/s^2]':>8} {'[%]':>9} {'load [N]':>9} {'[N]':>8} "
               f"{'steer [s]':>8} {'[kJ]':>6} {'[kJ]':>6}")
    for m in metrics:
        typer.echo(f"{m.label:<28} {m.peak_ay:>8.2f} {show(m.ay_overshoot_pct, '9.1f'):>9} "
                   f"{m.min_inner_wheel_load:>9.0f} {m.peak_dfz:>8.0f} "
                   f"{m.counter_steer_s:>8.2f} {m.actuator_energy_kj:>6.2f} "
                   f"{m.supply_energy_kj:>6.2f} {_lift_text(m):>6}")
    for m in metrics:
        if m.rolled_over:
            typer.echo(f"note: {m.label}: the vehicle rolls over at {m.roll_over_time_s:.2f} s "
                       "(the rear module passed its stability angle); the run stops there",
                       err=True)


def _lift_text(m) -> str:
    if m.rolled_over:
        return "ROLLED"
    return "yes" if m.wheel_lifted else "no"


@app.command("compare-models",
             help="The paper's section 5: three chirps (±45° at the steering wheel, ±10° of "
                  "tilt demand, and the two combined under DTC) through the linear and the "
                  "non-linear model at one speed. Writes compare.csv, fit.json (normalised "
                  "RMS errors), overlay plots chirp_*.png (figures 14-19), fit_*.png, and "
                  "tilt_fit.png: the non-linear tilt response against the first-order lag of "
                  "eq 57 and the best-fitting one (figure 12).")
@_domain_errors
def compare_models_command(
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
    steer_demand: SteerOpt = None,
    actuator: ActuatorOpt = None,
    set_: SetOpt = None,
) -> None:
    """Compare the linear and non-linear models."""
    import math

    for name, value in (("--speed", speed), ("--f0", f0), ("--f1", f1), ("--length", length)):
        if not value > 0 or not math.isfinite(value):
            raise TiltgainError(f"{name}: must be > 0, got {value:g}")
    if not math.isfinite(scale) or scale <= 0:
        raise TiltgainError(f"--scale: must be > 0, got {scale:g}")
    cfg = _load(config, set_, steer_demand=steer_demand, actuator=actuator)
    from .compare_models import compare_models, first_order_fit
    from .tilt_actuator import tilt_time_constant
    from .writers import compare_csv, json_text, staged_output, write_text

    cases = compare_models(cfg, speed, f0=f0, f1=f1, length=length,
                           steer_amplitude=scale * math.radians(45.0),
                           tilt_amplitude=scale * math.radians(10.0))
    tilt = next(c for c in cases if c.name == "tilt")
    tau_fit, fit_error, fit = first_order_fit(tilt.linear.t, tilt.theta_d,
                                             tilt.nonlinear.theta)
    tau = tilt_time_constant(cfg.vehicle.hydraulics)
    header = (f"tiltgain {__version__}; config sha256 {cfg.digest()}; {cfg.name}; "
              f"{speed:g} km/h; chirps {f0:g}-{f1:g} Hz over {length:g} s")
    doc = {"tool": "tiltgain", "version": __version__, "config_sha256": cfg.digest(),
           "vehicle": cfg.name, "speed_kmh": speed, "sweep_hz": [f0, f1], "length_s": length,
           "nrms": {c.name: c.nrms for c in cases},
           "cases": {c.name: c.title for c in cases},
           "tilt_fit": {"tau_eq57_s": tau, "tau_best_s": tau_fit,
                        "nrms_eq57": tilt.nrms["theta"], "nrms_best": fit_error}}
    with staged_output(out) as stage:
        write_text(stage / "compare.csv", compare_csv(cases, header))
        write_text(stage / "fit.json", json_text(doc))
        names = ["compare.csv", "fit.json"]
        if not no_plots:
            names += _compare_plots(cases, tilt, tau, tau_fit, fit, stage)
    if not quiet:
        typer.echo(f"{cfg.name}: linear against non-linear model at {speed:g} km/h "
                   "(normalised RMS error)")
        typer.echo(f"{'chirp':<10} {'ay':>7} {'dFz':>7} {'tilt':>7}")
        for c in cases:
            typer.echo(f"{c.name:<10} " + " ".join(
                f"{'-' if math.isnan(c.nrms[k]) else format(c.nrms[k], '.3f'):>7}"
                for k in ("a_y", "dF_z", "theta")))
        typer.echo(f"tilt lag: eq 57 gives tau = {tau:.3f} s; the non-linear tilt response is "
                   f"fitted best by tau = {tau_fit:.3f} s (NRMS {fit_error:.3f})")
        typer.echo(f"wrote {', '.join(str(out / n) for n in names)}")


def _compare_plots(cases, tilt, tau: float, tau_fit: float, fit, stage: Path) -> list[str]:
    from .plots import chirp_figure, fit_figure, save, tilt_fit_figure

    names = []
    for case in cases:
        save(chirp_figure(case), stage / f"chirp_{case.name}.png")
        names.append(f"chirp_{case.name}.png")
    for output, label, name in (("a_y", "ay [m/s²]", "fit_ay.png"),
                                ("dF_z", "ΔFz [N]", "fit_dfz.png")):
        save(fit_figure(cases, output, label), stage / name)
        names.append(name)
    save(tilt_fit_figure(tilt, tau, tau_fit, fit), stage / "tilt_fit.png")
    names.append("tilt_fit.png")
    return names


def run() -> None:
    """Console-script entry point."""
    app(prog_name="tiltgain")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
