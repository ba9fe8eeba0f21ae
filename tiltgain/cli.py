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
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]
    = False,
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


def run() -> None:
    """Console-script entry point."""
    app(prog_name="tiltgain")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
