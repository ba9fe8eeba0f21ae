"""Options shared by the commands, declared once, and the loading of the vehicle file.

Each design option (``--steer-demand``, ``--criterion``, ...) overrides one key of the vehicle
file. :func:`with_overrides` adds the named ones to a command and hands the command a list of
:class:`~tiltgain.config.Override`, so that every command spells them the same way.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Optional, TypeVar

import typer

from ..errors import ConfigError, ModelError
from ..params import ACTUATOR_MODELS, CRITERIA, INFEASIBLE_POLICIES, STEER_DEMAND_LAWS

__all__ = ["ConfigArg", "ManoeuvreArg", "QuietOpt", "NoPlotsOpt", "StrictOpt", "out_option",
           "check_calibration_options", "design_schedule", "undecided_text", "with_overrides",
           "load", "parse_formats", "check_speed", "check_gains", "check_out_first", "time_limit"]

ConfigArg = Annotated[Path, typer.Argument(
    metavar="CONFIG", help="Vehicle file (YAML), e.g. configs/clever.yaml.", show_default=False)]
ManoeuvreArg = Annotated[Path, typer.Argument(
    metavar="MANOEUVRE", help="Manoeuvre file (YAML), e.g. configs/manoeuvres/step-ayd.yaml.",
    show_default=False)]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]
NoPlotsOpt = Annotated[bool, typer.Option("--no-plots", help="Skip the PNG plots.")]
StrictOpt = Annotated[bool, typer.Option(
    "--strict", help="Exit with code 1 when the run does not meet what it checks (see the "
                     "command's description).")]


def out_option(default: str) -> Any:
    """The ``--out DIR`` option with a command's default folder."""
    return Annotated[Path, typer.Option(
        "--out", "-o", help="Output directory: created if needed, replaced as a whole "
                            f"when the run succeeds. [default: {default}]",
        show_default=False)]


# name of the parameter -> (key of the vehicle file, the option)
OVERRIDES: dict[str, tuple[str, Any]] = {
    "steer_demand": ("controller.steer_demand", Annotated[Optional[str], typer.Option(
        "--steer-demand", metavar="|".join(STEER_DEMAND_LAWS),
        help="Steer demand law: 'kinematic' is the paper's eq 6 (δd = L·ayd/V²); "
             "'compensated' makes the steady-state ay equal ayd at every speed. "
             "[default: from the file]")]),
    "criterion": ("sweep.criterion", Annotated[Optional[str], typer.Option(
        "--criterion", metavar="|".join(CRITERIA),
        help="What |ay/ayd| must do over the band: 'no-rise' never above its steady-state "
             "value, 'monotone' never increase with frequency, 'below-demand' never above "
             "0 dB. [default: from the file]")]),
    "band": ("sweep.band", Annotated[Optional[tuple[float, float]], typer.Option(
        "--band", metavar="FMIN FMAX",
        help="Frequency band of the criterion [Hz], e.g. --band 0.01 2. "
             "[default: from the file]")]),
    "speeds": ("sweep.speeds", Annotated[Optional[str], typer.Option(
        "--speeds", metavar="START:STOP:STEP|V1,V2,...",
        help="Speeds of the table [km/h], e.g. 10:120:10 or 30,60,90. "
             "[default: from the file]")]),
    "tol_db": ("sweep.tol", Annotated[Optional[float], typer.Option(
        "--tol-db", metavar="DB",
        help="How far |ay/ayd| may exceed the criterion [dB]. [default: from the file]")]),
    "k_max": ("sweep.k_max", Annotated[Optional[float], typer.Option(
        "--k-max", metavar="K",
        help="Largest steering gain the optimiser may choose [rad/rad]. "
             "[default: from the file]")]),
    "infeasible": ("sweep.infeasible", Annotated[Optional[str], typer.Option(
        "--infeasible", metavar="|".join(INFEASIBLE_POLICIES),
        help="Rows where no gain meets the criterion: 'hold' the gain of the nearest speed "
             "that meets it (status held), write the 'least-rise' gain (status least-rise; "
             "may be k_max), or 'fail' (exit 1, no table). [default: from the file]")]),
    "points_per_decade": ("sweep.points_per_decade", Annotated[Optional[int], typer.Option(
        "--points-per-decade", metavar="N",
        help="Density of the log-spaced frequency grid. [default: from the file]")]),
    "actuator": ("model.actuator", Annotated[Optional[str], typer.Option(
        "--actuator", metavar="|".join(ACTUATOR_MODELS),
        help="Tilt loop model: 'first-order' lag of eq 57 or the 'full' hydraulics of eq 56. "
             "[default: from the file]")]),
    "freq_range": ("sweep.plot_band", Annotated[Optional[tuple[float, float]], typer.Option(
        "--freq-range", metavar="FMIN FMAX",
        help="Frequencies to plot and tabulate [Hz]. [default: sweep.plot_band of the file]")]),
    "set_": ("", Annotated[Optional[list[str]], typer.Option(
        "--set", metavar="KEY=VALUE",
        help="Replace one value of the vehicle file, e.g. --set lateral.sigma_f=0.3 (the "
             "key's unit is implied). Repeatable.")]),
}

DESIGN = ("steer_demand", "criterion", "band", "speeds", "tol_db", "k_max", "infeasible",
          "points_per_decade", "actuator", "set_")
"""The options of a command that designs gains (sweep, and bode without --speeds)."""

_F = TypeVar("_F", bound=Callable[..., Any])


def with_overrides(*names: str) -> Callable[[_F], _F]:
    """Add the named override options to a command; it receives ``overrides=[Override, ...]``.

    The command's own parameters come first in ``--help``, then these, in the order given.
    """

    def decorate(func: _F) -> _F:
        from ..config import Override

        signature = inspect.signature(func, eval_str=True)
        own = [p for p in signature.parameters.values() if p.name != "overrides"]
        extra = [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=None,
                                   annotation=OVERRIDES[name][1]) for name in names]

        @functools.wraps(func)
        def command(*args: Any, **kwargs: Any) -> Any:
            overrides = []
            for text in kwargs.pop("set_", None) or []:
                overrides.append(parse_set(text))
            for name in names:
                if name == "set_":
                    continue
                value = kwargs.pop(name)
                if value is not None:
                    key, info = OVERRIDES[name]
                    overrides.append(Override(key, list(value) if isinstance(value, tuple)
                                              else value, _flag(info)))
            try:
                return func(*args, overrides=overrides, **kwargs)
            except ModelError as exc:
                # a model or integrator failure names the vehicle file (and the options)
                config = kwargs.get("config", args[0] if args else None)
                text = str(exc)
                if config is not None and not text.startswith(str(config)):
                    given = [f"{o.origin} {o.value}" if o.origin != "--set"
                             else f"--set {o.key}={o.value}" for o in overrides]
                    suffix = f" [options: {', '.join(given)}]" if given else ""
                    raise type(exc)(f"{config}: {text}{suffix}") from None
                raise

        command.__signature__ = signature.replace(  # type: ignore[attr-defined]
            parameters=[*own, *extra])
        command.__annotations__ = {}
        return command  # type: ignore[return-value]

    return decorate


def _flag(option: Any) -> str:
    """The flag of an override option, e.g. ``"--steer-demand"``."""
    info = option.__metadata__[0]
    return str(info.param_decls[0] if info.param_decls else info.default)


def parse_set(text: str) -> Any:
    """One ``--set section.key=value`` option as an Override."""
    from ..io.vehicle_file import parse_set_option

    return parse_set_option(text)


def load(config: Path, overrides: list[Any]) -> Any:
    """The validated vehicle file with the command line's overrides."""
    from ..io.vehicle_file import load_config

    return load_config(config, overrides)


def parse_formats(values: Optional[list[str]], known: tuple[str, ...]) -> list[str]:
    """``--format csv,h`` (repeatable) as a list of known format names, in order, once each."""
    if not values:
        return list(known)
    chosen: list[str] = []
    for value in values:
        for item in value.split(","):
            item = item.strip().lower()
            if item not in known:
                raise ConfigError("--format", "", f"unknown format '{item}' "
                                  f"(choose from {', '.join(known)})")
            if item not in chosen:
                chosen.append(item)
    return chosen


def check_speed(speed: float, option: str = "--speed") -> None:
    """A speed option [km/h] inside the plausible range, or exit 2 naming the option."""
    import math

    from ..params import SPEED_RANGE_KMH

    lo, hi = SPEED_RANGE_KMH
    if not (math.isfinite(speed) and lo <= speed <= hi):
        raise ConfigError(option, "", f"must be in [{lo:g}, {hi:g}] km/h, got {speed:.6g}")


MAX_GAINS = 20
"""Most ``--gain`` values of one command (each is a curve or a simulation)."""


def check_gains(gains: Optional[list[float]], option: str = "--gain") -> None:
    """Steering gains [rad/rad] inside the range sweep.k_max may take, or exit 2."""
    import dataclasses

    from ..params import SweepSettings

    bound = next(f for f in dataclasses.fields(SweepSettings) if f.name == "k_max"
                 ).metadata["bound"]
    if len(gains or []) > MAX_GAINS:
        raise ConfigError(option, "", f"given {len(gains or [])} times; at most {MAX_GAINS} "
                                      "gains are allowed in one run")
    for k in gains or []:
        if not (k == 0 or bound.contains(k)):
            raise ConfigError(option, "", f"must be 0 or {bound.text} rad/rad, got {k:.6g}")


def check_out_first(out: Path) -> Path:
    """The ``--out`` folder checked before anything is computed (exit 2 at once if unusable)."""
    from ..io.staging import check_out

    return check_out(out)


def time_limit() -> Optional[float]:
    """Wall-clock limit of one integration [s] from ``TILTGAIN_TIME_LIMIT`` (default: none
    given, the model's own)."""
    import math
    import os

    text = os.environ.get("TILTGAIN_TIME_LIMIT", "").strip()
    if not text:
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ConfigError("TILTGAIN_TIME_LIMIT", "", f"must be a number of seconds > 0, got "
                                                     f"{text[:40]!r}")
    return value


def check_calibration_options(cal_prefix: str, nan_row: str) -> None:
    """``--cal-prefix`` must be a C identifier prefix; ``--nan-row`` highest or lowest."""
    import re

    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]{0,40}", cal_prefix):
        raise ConfigError("--cal-prefix", "", "must be a C identifier prefix (letters, digits, "
                          f"'_'; not starting with a digit), got {cal_prefix!r}")
    if nan_row not in ("highest", "lowest"):
        raise ConfigError("--nan-row", "", f"must be highest or lowest, got {nan_row!r}")


def design_schedule(cfg: Any, robust: Optional[Path], **sweep_options: Any) -> tuple[Any, Any]:
    """The schedule a command writes or checks: the sweep, or with ``--robust`` the robust one.

    Returns
    -------
    schedule : Schedule
    robust : RobustSchedule or None
        The robust design (with the limiting vehicle per speed) when ``robust`` is given.
    """
    if robust is not None:
        from ..design.robust import robust_schedule
        from ..io.study_file import load_study

        rb = robust_schedule(cfg, load_study(robust, base=cfg))
        return rb.schedule, rb
    from ..design.sweep import sweep

    return sweep(cfg, **sweep_options), None


def undecided_text(schedule: Any) -> str:
    """Why rows are left undecided (exit 1): the policy fails them, or there is nothing to hold."""
    n, total = len(schedule.undecided), len(schedule.rows)
    if schedule.config.sweep.infeasible == "hold":
        why = ("no speed of the table meets it, so there is no gain to hold (--infeasible "
               "least-rise keeps the least-rise gains)")
    else:
        why = "sweep.infeasible is 'fail' (--infeasible hold or least-rise decides them)"
    return f"{n} of {total} speeds have no gain that meets the criterion and {why}"
