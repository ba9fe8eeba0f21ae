"""The options of the commands, each declared once as a typer ``Annotated`` alias, and their
parsing into what the workflows take.

A command lists the aliases it takes in its own signature (``steer_demand: SteerDemandOpt =
None``), so ``--help`` shows exactly its signature. Each design option (``--steer-demand``,
``--criterion``, ...) overrides one key of the vehicle file; :func:`overrides` turns the
values given into :class:`~tiltgain.config.Override` objects (``--set`` first, then each
option, so an option wins over a ``--set`` of the same key). The checks here refuse a bad
option before anything is read or computed (exit 2 naming the option).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Optional

import typer
from typer.models import TyperPath

from ..choices import ACTUATOR_MODELS, CRITERIA, ENGINES, INFEASIBLE_POLICIES, STEER_DEMAND_LAWS
from ..errors import ConfigError, EnvironmentSetupError, ModelError

if TYPE_CHECKING:
    from ..config import Override

__all__ = ["PATH", "ConfigArg", "ManoeuvreArg", "OutOpt", "QuietOpt", "NoPlotsOpt",
           "SteerDemandOpt", "CriterionOpt", "BandOpt", "SpeedsOpt", "TolDbOpt", "KMaxOpt",
           "InfeasibleOpt", "RobustInfeasibleOpt", "PointsPerDecadeOpt", "ActuatorOpt",
           "FreqRangeOpt", "SetOpt", "overrides", "naming_vehicle_file", "parse_formats",
           "check_speed", "check_out", "time_limit", "EngineOpt"]


class _PathName(TyperPath):
    """A file or folder named on the command line: any text but the empty one, which the
    system reads as the current folder (``--out ''`` would be ``.``, ``--markdown ''`` the
    folder itself). Every path option and argument of the commands takes it
    (``click_type=PATH``), so ``--out "$UNSET"`` is exit 2 naming the option; otherwise it is
    typer's own type of a ``Path`` parameter."""

    def convert(self, value: Any, param: Any, ctx: Any) -> Any:
        if isinstance(value, str) and not value:
            self.fail("is empty (give a file or folder name)", param, ctx)
        return super().convert(value, param, ctx)


PATH = _PathName()
"""The click type of every path option: refuses an empty name (exit 2, naming the option)."""

ConfigArg = Annotated[Path, typer.Argument(
    metavar="CONFIG", help="Vehicle file (YAML), e.g. configs/clever.yaml.", show_default=False,
    click_type=PATH)]
ManoeuvreArg = Annotated[Path, typer.Argument(
    metavar="MANOEUVRE", help="Manoeuvre file (YAML), e.g. configs/manoeuvres/step-ayd.yaml.",
    show_default=False, click_type=PATH)]
OutOpt = Annotated[Path, typer.Option(
    "--out", "-o", help="Output directory (created if needed; replaced as a whole when the "
                        "run succeeds).", click_type=PATH)]
QuietOpt = Annotated[bool, typer.Option("--quiet", "-q", help="Print nothing but errors.")]
NoPlotsOpt = Annotated[bool, typer.Option("--no-plots", help="Skip the PNG plots.")]
EngineOpt = Annotated[str, typer.Option(
    "--engine", metavar="|".join(ENGINES),
    help="Integrator of the non-linear model: 'python', or 'compiled' with numba (pip install "
         "'tiltgain[fast]'; about 17x faster a run, but its first run in a process loads the "
         "compiled code, about 0.6 s). Both give the same results, bit for bit. 'auto' "
         "compiles jobs of 20 runs or more when numba is installed.")]
ReportPageOpt = Annotated[bool, typer.Option(
    "--report", help="Also write report.html (one self-contained page for a reviewer, plots "
                     "inline) and report.md (its Markdown, for $GITHUB_STEP_SUMMARY) into the "
                     "output folder, as `tiltgain report` does.")]
# The options that override one key of the vehicle file each.
SteerDemandOpt = Annotated[Optional[str], typer.Option(
    "--steer-demand", metavar="|".join(STEER_DEMAND_LAWS),
    help="Steer demand law: 'kinematic' is the paper's eq 6 (δd = L·ayd/V²); "
         "'compensated' makes the steady-state ay equal ayd at every speed. "
         "[default: from the file]")]
CriterionOpt = Annotated[Optional[str], typer.Option(
    "--criterion", metavar="|".join(CRITERIA),
    help="What |ay/ayd| must do over the band: 'no-rise' never above its steady-state "
         "value, 'monotone' never increase with frequency, 'below-demand' never above "
         "0 dB. [default: from the file]")]
BandOpt = Annotated[Optional[tuple[float, float]], typer.Option(
    "--band", metavar="FMIN FMAX",
    help="Frequency band of the criterion [Hz], e.g. --band 0.01 2. "
         "[default: from the file]")]
SpeedsOpt = Annotated[Optional[str], typer.Option(
    "--speeds", metavar="START:STOP:STEP|V1,V2,...",
    help="Speeds of the table [km/h], e.g. 10:120:10 or 30,60,90. "
         "[default: from the file]")]
TolDbOpt = Annotated[Optional[float], typer.Option(
    "--tol-db", metavar="DB",
    help="How far |ay/ayd| may exceed the criterion [dB]. [default: from the file]")]
KMaxOpt = Annotated[Optional[float], typer.Option(
    "--k-max", metavar="K",
    help="Largest steering gain the optimiser may choose [rad/rad]. "
         "[default: from the file]")]


def _infeasible(hold: str) -> Any:
    """The ``--infeasible`` option, its 'hold' told as the command holds (docs/optimiser.md,
    docs/scale.md)."""
    return typer.Option(
        "--infeasible", metavar="|".join(INFEASIBLE_POLICIES),
        help=f"Rows where no gain meets the criterion: 'hold' {hold} (status held), write "
             "the 'least-rise' gain (status least-rise; may be k_max), or 'fail' (exit 1, "
             "no table). [default: from the file]")


_HOLD = ("K*, the gain at the feasibility boundary V* nearest the row (the speed, found "
         "between the table's, where a gain starts to meet it)")
InfeasibleOpt = Annotated[Optional[str], _infeasible(_HOLD)]
RobustInfeasibleOpt = Annotated[Optional[str], _infeasible(
    _HOLD + "; with --robust, the common gain of the nearest table speed that has one")]
"""``--infeasible`` of the commands that take ``--robust`` (sweep, check)."""
PointsPerDecadeOpt = Annotated[Optional[int], typer.Option(
    "--points-per-decade", metavar="N",
    help="Density of the log-spaced frequency grid. [default: from the file]")]
ActuatorOpt = Annotated[Optional[str], typer.Option(
    "--actuator", metavar="|".join(ACTUATOR_MODELS),
    help="Tilt servo model of the linear design: 'first-order' lag of eq 57 (the paper's), "
         "'second-order' eq 56 with the cabin inertia on the piston, 'coupled' eqs 54-55 "
         "with the cabin moment of eq 33 on the piston, or 'full' eq 56 with the piston "
         "alone. [default: hydraulics.actuator of the file]")]
FreqRangeOpt = Annotated[Optional[tuple[float, float]], typer.Option(
    "--freq-range", metavar="FMIN FMAX",
    help="Frequencies to plot and tabulate [Hz]. [default: sweep.plot_band of the file]")]
SetOpt = Annotated[Optional[list[str]], typer.Option(
    "--set", metavar="KEY=VALUE",
    help="Replace one value of the vehicle file, e.g. --set lateral.sigma_f=0.3 (the "
         "key's unit is implied). Repeatable.")]

_KEYS: dict[str, tuple[str, Any]] = {
    "steer_demand": ("controller.steer_demand", SteerDemandOpt),
    "criterion": ("sweep.criterion", CriterionOpt),
    "band": ("sweep.band", BandOpt),
    "speeds": ("sweep.speeds", SpeedsOpt),
    "tol_db": ("sweep.tol", TolDbOpt),
    "k_max": ("sweep.k_max", KMaxOpt),
    "infeasible": ("sweep.infeasible", InfeasibleOpt),
    "points_per_decade": ("sweep.points_per_decade", PointsPerDecadeOpt),
    "actuator": ("hydraulics.actuator", ActuatorOpt),
    "freq_range": ("sweep.plot_band", FreqRangeOpt),
}
"""Parameter name of each override option -> (key of the vehicle file, its alias)."""


def _flag(option: Any) -> str:
    """The flag of an option alias, e.g. ``"--steer-demand"``."""
    info = option.__metadata__[0]
    return str(info.param_decls[0] if info.param_decls else info.default)


def overrides(set_: Sequence[str] | None = None, **options: Any) -> list[Override]:
    """The overrides of a command line: each ``--set KEY=VALUE``, then each option given.

    Parameters
    ----------
    set_ : sequence of str, optional
        The ``--set`` values.
    **options
        The override options by parameter name (``steer_demand=...``, keys of the module's
        table); None means not given.
    """
    from ..config import Override
    from ..io.inputs.vehicle_file import parse_set_option

    out = [parse_set_option(text) for text in set_ or ()]
    for name, value in options.items():
        if value is not None:
            key, alias = _KEYS[name]
            out.append(Override(key, list(value) if isinstance(value, tuple) else value,
                                _flag(alias)))
    return out


@contextmanager
def naming_vehicle_file(config: Path, given: Sequence[Override]) -> Iterator[None]:
    """A model or integrator failure inside the block names the vehicle file and the options.

    ``vehicle.yaml: <what failed> [options: --steer-demand kinematic, --set ...]``.
    """
    try:
        yield
    except ModelError as exc:
        text = str(exc)
        if text.startswith(str(config)):
            raise
        shown = [f"{o.origin} {o.value}" if o.origin != "--set" else f"--set {o.key}={o.value}"
                 for o in given]
        suffix = f" [options: {', '.join(shown)}]" if shown else ""
        raise type(exc)(f"{config}: {text}{suffix}") from None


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
    """A speed option [km/h] inside the plausible range, or exit 2 naming the option
    (:func:`tiltgain.workflows.arguments.check_speed`, the rule the workflows apply)."""
    from ..workflows.arguments import check_speed as check

    check(speed, option, kmh=True)


def check_out(out: Path) -> Path:
    """The ``--out`` folder checked before anything is read or computed (exit 2 at once if
    it cannot be used); the workflow checks it again and writes there."""
    from ..io.staging import check_out as check

    return check(out)


def time_limit() -> Optional[float]:
    """Wall-clock limit of one integration [s] from ``TILTGAIN_TIME_LIMIT`` (default: none
    given, the model's own).

    Raises
    ------
    EnvironmentSetupError
        When the variable is set to anything but a number of seconds > 0 (exit 2).
    """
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
        raise EnvironmentSetupError(f"TILTGAIN_TIME_LIMIT: must be a number of seconds > 0, "
                                    f"got {text[:40]!r}")
    return value
