"""Robust schedules: one gain per speed that meets the criterion for every sampled vehicle.

The controller on the road runs one table: the nominal vehicle's demand gains Kδd, Kθd and
one Kδθ per speed. Every sampled vehicle is therefore evaluated with the nominal demand gains
(not with its own compensated law), and its own steady-state ay/ayd is its ``no-rise``
reference.

Each vehicle's admissible set of Kδθ is given by its bounds (:mod:`.optimiser`); the set of
gains admissible for all vehicles is their intersection, which is the admissible set of the
union of all bounds. The smallest common gain is therefore found exactly on the stacked bounds
of all vehicles (:mod:`.common`); where the intersection is empty the same solvers give the gain
that minimises the worst excess over all vehicles, and the row is marked infeasible. The vehicle
whose bound is the worst at the chosen gain limits that speed.

``monotone`` uses the one pair-subset solver (:func:`.monotone.monotone_gain`) on all
vehicles' responses jointly: subsets of every vehicle's pair bounds, grown until the
candidate meets all pairs of all vehicles. Under the ``coupled`` servo the closed loop is
linear-fractional in Kδθ and, with the nominal demand gains, each vehicle's steady state (its
``no-rise`` reference) moves with Kδθ: one quartic bound per vehicle and frequency, solved on
growing subsets the same way (:func:`.common.common_fractional_gain`); a vehicle "turns
against the demand" when its steady state at the common gain is not positive.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..errors import ConfigError, ModelError
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray
from ..linear.response import check_open_loop, open_loop
from ..linear.vehicle_system import model_blocks
from ..units import ms_to_kmh
from .batch import hold_gains
from .between import Plant
from .common import (
    common_gain,
    common_monotone_gain,
    worst_at,
)
from .feasibility import TOLERANCE_KMH, Boundary
from .robust_rows import _common, _robust_boundaries, _row_state, _stacked, vehicle_groups
from .rows import row_excess_db, schedule_rows
from .rowsolve import (
    INFEASIBLE,
    OK,
    Rows,
    closed_loops,
    optimise_rows,
    search_least_rise,
    search_reference,
)
from .sampling import Samples, StudySpec, sample
from .schedule import Schedule, ScheduleRow, frequency_grid

__all__ = ["RobustRow", "Robust", "robust_schedule", "vehicle_groups", "common_gain",
           "common_monotone_gain", "worst_at"]


@dataclass(frozen=True)
class RobustRow:
    """One speed of a robust schedule.

    Attributes
    ----------
    speed_kmh : float
    gain : float
        The smallest Kδθ meeting the criterion for every vehicle [rad/rad] (or, when none
        does, the one with the least worst excess).
    status : str
        ``ok`` or ``infeasible`` (no common gain, or a vehicle turns against the demand in a
        steady turn, or is unstable).
    limiting_vehicle : int
        Index of the vehicle whose bound is the worst at ``gain`` (0: the nominal vehicle,
        i: sample i − 1).
    limiting_label : str
        Its variant label and sampled values.
    excess_db : float
        The worst excess over the criterion at ``gain`` over all vehicles [dB].
    nominal_gain : float
        The nominal vehicle's own minimum gain [rad/rad].
    table_gain : float
        The gain the table holds at this speed [rad/rad]: ``gain``, or where ``status`` is
        infeasible the ``sweep.infeasible`` policy's choice (held: the common gain at the
        nearest robust feasibility boundary on its side).
    table_status : str
        The table row's status: ``ok``, ``held``, ``least-rise`` or ``infeasible``.
    """

    speed_kmh: float
    gain: float
    status: str
    limiting_vehicle: int
    limiting_label: str
    excess_db: float
    nominal_gain: float
    table_gain: float
    table_status: str


@dataclass(frozen=True)
class Robust:
    """A robust schedule: the usual table (nominal vehicle at the robust gains) and the rows.

    Attributes
    ----------
    schedule : Schedule
        One row per speed for the nominal vehicle at the robust gain; ``criterion_excess_db``
        is the worst over all vehicles and ``status`` the robust status.
    rows : tuple of RobustRow
    n_vehicles : int
        Vehicles the gains hold for, the nominal one included.
    study_digest : str
    left_out : tuple of (str, int)
        Sampled vehicles left out because they fail a cross-check of the vehicle file, counted
        per check (:data:`tiltgain.vehicle_checks.CROSS_CHECKS` names; empty when none).
    boundaries : tuple of Boundary
        The robust feasibility boundaries ``hold`` used (searched only under ``hold`` with
        rows to hold; empty otherwise), in increasing speed.
    """

    schedule: Schedule
    rows: tuple[RobustRow, ...]
    n_vehicles: int
    study_digest: str
    left_out: tuple[tuple[str, int], ...] = ()
    boundaries: tuple[Boundary, ...] = ()


def _label(samples: Samples, i: int) -> str:
    if i == 0:
        return "nominal"
    k = i - 1
    parts = [] if samples.labels[k] == "base" else [samples.labels[k]]
    parts += [f"{key}={samples.values[k, j]:.6g}" for j, key in enumerate(samples.keys)]
    return " ".join(parts)


def robust_schedule(config: Config, spec: StudySpec, samples: Samples | None = None,
                    block: int = 256,
                    progress: Callable[[int, int, str], None] | None = None) -> Robust:
    """The smallest gain at each speed that meets the criterion for every vehicle.

    Speeds with no common gain (or with a vehicle that turns against the demand or is
    unstable) are decided in the table by ``sweep.infeasible``: ``hold`` gives them the
    common gain at the nearest robust feasibility boundary on their side
    (:func:`_robust_boundaries`: the speed where a common gain starts or stops existing, by
    bisection on the same lattice as one vehicle's V*, so independent of the table's other
    speeds; :func:`~.batch.hold_gains` picks it, as for one vehicle) (status ``held``; the table's
    ``criterion_excess_db`` is the worst over all vehicles at that gain), ``least-rise`` the
    common gain of least worst excess, ``fail`` (or ``hold`` with no such speed) leaves them
    ``infeasible`` (no table is written; where vehicles are unstable at such a speed that is
    a ModelError naming the first of them). The :class:`RobustRow` keeps the per-speed truth: the
    least worst common gain, status ``infeasible``, its limiting vehicle; ``table_gain`` and
    ``table_status`` say what the table holds.

    Parameters
    ----------
    config : Config
        The nominal vehicle and the sweep settings.
    spec : StudySpec
        The sampled vehicles (its base should be ``config``).
    samples : Samples, optional
        Precomputed ``sample(spec)``.
    block : int
        Vehicles per numpy pass of the model.
    progress : callable, optional
        Called as ``progress(i, n, "<speed> km/h, <vehicles> vehicles")`` before each speed.

    Returns
    -------
    Robust

    Raises
    ------
    ModelError
        A speed left infeasible where the linear model of sampled vehicles is unstable.
    """
    s = config.sweep
    if s.criterion not in ("no-rise", "below-demand", "monotone"):  # pragma: no cover
        raise ConfigError("--robust", "sweep.criterion", f"unknown criterion {s.criterion}")
    samples = samples or sample(spec)
    freq = frequency_grid(s.band, s.points_per_decade)
    n_vehicles = samples.size + 1
    found, reports = [], []
    stacked: dict[float, Callable[[float], float]] = {}
    loops: dict[float, tuple[Callable[[float], BoolArray], BoolArray]] = {}
    unstable_at: dict[float, tuple[int, int]] = {}   # speed -> (how many, the first vehicle)
    for step, speed in enumerate(s.speeds_ms, start=1):
        if progress is not None:
            progress(step, len(s.speeds_ms), f"{ms_to_kmh(speed):g} km/h, {n_vehicles} "
                     "vehicles")
        rows_v, loop_stable = _stacked(config, spec, samples, speed, freq, block)
        gain, feasible, rise, worst, stacked[speed], use = _common(config, rows_v)
        ok_model = rows_v.stable
        limiting = int(np.flatnonzero(use)[worst]) if use.any() else 0
        kmh = round(ms_to_kmh(speed), 9)
        steady_bad, unstable, loop_bad, status = _row_state(rows_v, loop_stable, gain, feasible)
        if loop_bad.size:
            reports.append(f"{kmh:g} km/h: the steering loop through the coupled tilt servo of "
                           f"{loop_bad.size} vehicles is unstable at the common gain {gain:.4g} "
                           f"(first: vehicle {int(loop_bad[0])}); the row is marked "
                           "infeasible")
        if not feasible:
            reports.append(f"{kmh:g} km/h: no gain in 0..{s.k_max:g} meets the {s.criterion} "
                           f"criterion for all {n_vehicles} vehicles; the least worst, "
                           f"{gain:.4g}, still exceeds it by {rise - s.tol:.3g} dB on vehicle "
                           f"{limiting} ({_label(samples, limiting)})")
        if steady_bad.size:
            reports.append(f"{kmh:g} km/h: {steady_bad.size} vehicles turn against the demand "
                           f"in a steady turn with the nominal demand gains (first: vehicle "
                           f"{int(steady_bad[0])})")
        if unstable.size:
            reports.append(f"{kmh:g} km/h: the linear model of {unstable.size} vehicles is "
                           f"unstable (first: vehicle {int(unstable[0])}); they are left out "
                           "of the common gain and the row is marked infeasible")
        if unstable.size:
            unstable_at[speed] = (unstable.size, int(unstable[0]))
        found.append((speed, kmh, gain, feasible, rise, limiting, status))
        if status == "ok":   # only the speeds the policy may hold are measured again
            del stacked[speed]
        else:
            loops[speed] = (loop_stable, ok_model)
    # The sweep.infeasible policy over the speeds: hold at the nearest robust feasibility
    # boundary on the row's side (hold_gains, as one vehicle's sweep holds at its V*).
    kmh_all = [f[1] for f in found]
    ok_all = [f[6] == "ok" for f in found]
    boundaries: tuple[Boundary, ...] = ()
    held = np.full(len(found), np.nan)
    if s.infeasible == "hold" and any(ok_all) and not all(ok_all):
        boundaries = _robust_boundaries(config, spec, samples, kmh_all, ok_all, freq, block)
        codes = np.array([[OK if o else INFEASIBLE for o in ok_all]])
        held = hold_gains(kmh_all, codes, [boundaries])[0]
    rows, table = [], []
    for j, (speed, kmh, gain, _, rise, limiting, status) in enumerate(found):
        t_gain, t_status, t_rise = gain, status, rise
        if status != "ok":
            if s.infeasible == "least-rise":
                t_status = "least-rise"
            elif s.infeasible == "hold" and np.isfinite(held[j]):
                t_gain = float(held[j])
                t_rise = stacked[speed](t_gain)
                t_status = "held"
                b = min((x for x in boundaries if x.gain == t_gain),
                        key=lambda x: (abs(x.speed_kmh - kmh), -x.speed_kmh))
                where = ("the robust V* =" if b.infeasible_side == "below"
                         else "the robust feasibility boundary at")
                reports.append(f"{kmh:g} km/h: held (sweep.infeasible = hold) at {t_gain:.4g}, "
                               f"the smallest common gain at {where} {b.speed_kmh:.6g} km/h "
                               "(the lowest speed with a common gain, found by bisection "
                               f"to {TOLERANCE_KMH:.2g} km/h); the worst vehicle exceeds the "
                               f"criterion at {kmh:g} km/h by {t_rise - s.tol:.3g} dB")
                loop_at, usable = loops[speed]
                held_bad = np.flatnonzero(usable & ~loop_at(t_gain))
                if held_bad.size:
                    reports.append(f"{kmh:g} km/h: at the held gain {t_gain:.4g} the steering "
                                   "loop through the coupled tilt servo of "
                                   f"{held_bad.size} vehicles is unstable (first: vehicle "
                                   f"{int(held_bad[0])})")
            else:
                why = ("no speed has a common gain, so there is none to hold"
                       if s.infeasible == "hold" else "sweep.infeasible = fail")
                reports.append(f"{kmh:g} km/h: left undecided ({why}); no table is written")
        table.append((t_gain, t_status, t_rise))
        rows.append((speed, kmh, gain, status, limiting, rise))
    undecided = [speed for (speed, *_), (_, t_status, _) in zip(found, table, strict=True)
                 if t_status == "infeasible" and speed in unstable_at]
    if undecided:   # no table for want of a usable model, not of a gain: a model failure
        _raise_unstable(spec, samples, freq, undecided[0], *unstable_at[undecided[0]],
                        n_vehicles)
    nominal, schedule_rows_ = _nominal_rows(config, freq, table)
    out = tuple(RobustRow(speed_kmh=kmh, gain=gain, status=status, limiting_vehicle=limiting,
                          limiting_label=_label(samples, limiting),
                          excess_db=float(row_excess_db(rise, status == "ok", s.tol)),
                          nominal_gain=float(nominal[j]),
                          table_gain=table[j][0], table_status=table[j][1])
                for j, (_, kmh, gain, status, limiting, rise) in enumerate(rows))
    schedule = Schedule(config=config, freq_hz=freq, rows=tuple(schedule_rows_),
                        reports=tuple(reports))
    return Robust(schedule=schedule, rows=out, n_vehicles=n_vehicles,
                  study_digest=spec.digest(), boundaries=boundaries)


def _raise_unstable(spec: StudySpec, samples: Samples, freq: FloatArray, speed: float,
                    count: int, vehicle: int, n_vehicles: int) -> None:
    """Raise the ModelError of a speed left undecided where sampled vehicles are unstable,
    naming the first of them and its unstable block as a sweep of that vehicle would."""
    _, p = next(vehicle_groups(spec, samples, np.array([vehicle - 1])))
    what = "its linear model is unstable"
    try:
        check_open_loop(open_loop(model_blocks(p, np.array([speed])), freq, with_dfz=False))
    except ModelError as exc:
        what = str(exc)
    raise ModelError(f"--robust {spec.source}: at {ms_to_kmh(speed):g} km/h the linear model "
                     f"of {count} of {n_vehicles} vehicles is unstable, so no robust gain can "
                     f"be decided there; the first, vehicle {vehicle} "
                     f"({_label(samples, vehicle)}): {what}")


def _nominal_rows(config: Config, freq: FloatArray,
                  table: list[tuple[float, str, float]],
                  ) -> tuple[FloatArray, list[ScheduleRow]]:
    """The nominal vehicle's own minimum gains (its least-rise gain where it has none) and
    the table's rows: the nominal vehicle at the robust gains, statuses and excesses."""
    s = config.sweep
    speeds = np.asarray(s.speeds_ms, dtype=float)
    plant = Plant(ParamSet.single(config.vehicle), freq, speeds)
    ol = plant.at(speeds)
    check_open_loop(ol)  # the nominal vehicle's model must be usable, as in a sweep
    cl, dtc = closed_loops(config, ol, plant.params)
    r = Rows.of(cl, ol.stable)
    d = optimise_rows(config, r)
    need = np.asarray(~d.feasible & r.stable)
    if s.criterion == "monotone":
        search_least_rise(config, r, d, need)
    else:
        search_reference(config, [(r, d, np.flatnonzero(need))])
    rows = schedule_rows(speeds, freq, cl, dtc, [g for g, _, _ in table],
                         [st for _, st, _ in table], [e for _, _, e in table], s.tol)
    return d.gain, rows
