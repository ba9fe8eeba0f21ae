"""Robust schedules: one gain per speed that meets the criterion for every sampled vehicle.

The controller on the road runs one table: the nominal vehicle's demand gains Kδd, Kθd and
one Kδθ per speed. Every sampled vehicle is therefore evaluated with the nominal demand gains
(not with its own compensated law), and its own steady-state ay/ayd is its ``no-rise``
reference.

Each vehicle's admissible set of Kδθ is given by its bounds (:mod:`.optimiser`); the set of
gains admissible for all vehicles is their intersection, which is the admissible set of the
union of all bounds. The smallest common gain is therefore found exactly by the same solver
on the stacked bounds of all vehicles (one row of N·F bounds per speed,
:func:`.intervals.batch_minimum_gain`); where the intersection is empty the same solver gives
the gain that minimises the worst excess over all vehicles, and the row is marked infeasible.
The vehicle whose bound is the worst at the chosen gain limits that speed.

``monotone`` uses the one pair-subset solver (:func:`.monotone.monotone_gain`) on all
vehicles' responses jointly: subsets of every vehicle's pair bounds, grown until the
candidate meets all pairs of all vehicles.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..errors import ConfigError
from ..linear.closed_loop import closed_loop_response
from ..linear.controller import demand_gains
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray, ComplexArray
from ..linear.response import check_open_loop
from ..units import ms_to_kmh
from .between import Plant
from .intervals import batch_minimum_gain, interval_range, level_free
from .monotone import monotone_gain
from .optimiser import IntArray
from .rows import schedule_rows
from .rowsolve import Rows, closed_loops, optimise_rows, search_least_rise, search_reference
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
        infeasible the ``sweep.infeasible`` policy's choice (held: the nearest speed's common
        gain).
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
    """

    schedule: Schedule
    rows: tuple[RobustRow, ...]
    n_vehicles: int
    study_digest: str
    left_out: tuple[tuple[str, int], ...] = ()


def vehicle_groups(spec: StudySpec, samples: Samples, index: IntArray | None = None,
                   ) -> Iterator[tuple[IntArray, ParamSet]]:
    """The samples (or those at ``index``) as ParamSets, one per variant.

    Yields
    ------
    (positions, ParamSet)
        ``positions`` into ``index`` (or into all samples).
    """
    index = np.arange(samples.size) if index is None else np.asarray(index)
    var = samples.variant[index]
    for v in np.unique(var):
        pos = np.flatnonzero(var == v)
        base = spec.base if v < 0 else spec.variants[int(v)][1]
        values = {k: samples.values[index[pos], j] for j, k in enumerate(samples.keys)}
        yield pos, ParamSet.from_values(base.vehicle, values) if values else ParamSet(
            base.vehicle, {}, pos.size)


def common_gain(a: ComplexArray, b: ComplexArray, tol_db: float, k_max: float,
                rows: int = 256) -> tuple[float, bool, float, int]:
    """The smallest K meeting ``|a + K·b| <= c`` for every row and column, c = 10^(tol/20).

    The union of all the bounds, i.e. the intersection of the rows' admissible sets, solved
    exactly without holding the solver's work arrays for all of them at once: the interval
    of each block of rows is intersected with the others'. When the intersection is empty,
    the bounds that cannot bind at the minimax level are dropped first (those whose largest
    ratio on [0, k_max] is below the largest of the bounds' own minima, which is a lower
    bound of that level; the solver then tests the same levels with the same outcome) and
    :func:`~tiltgain.design.intervals.batch_minimum_gain` runs on the rest.

    Parameters
    ----------
    a, b : ndarray
        Complex, shape (V, F): one row per vehicle (already divided by its reference).
    tol_db, k_max : float
    rows : int
        Rows per block.

    Returns
    -------
    (gain, feasible, rise_db, row)
        ``row``: the row whose bound is the worst at ``gain``.
    """
    V, F = a.shape
    if V == 0:
        return 0.0, False, 0.0, 0
    level = 10.0 ** (tol_db / 20.0)
    one = np.ones(1)
    blocks = [slice(i, min(i + rows, V)) for i in range(0, V, rows)]
    lo, hi = 0.0, float(k_max)
    for blk in blocks:
        al, be, na = (x.reshape(1, -1) for x in level_free(a[blk], b[blk]))
        k1, k2 = interval_range(al, be, na, one, np.full(1, level), float(k_max))
        lo, hi = max(lo, float(k1[0])), min(hi, float(k2[0]))
    if lo <= hi:
        gain, feasible = lo, True
    else:
        floor = 0.0
        for blk in blocks:
            al, be, _ = level_free(a[blk], b[blk])
            with np.errstate(divide="ignore", invalid="ignore"):
                kstar = np.clip(np.where(al > 0, -be / al, 0.0), 0.0, float(k_max))
            floor = max(floor, float(np.max(np.abs(a[blk] + kstar * b[blk]))))
        floor *= 1.0 - 1e-9
        keep = []
        for blk in blocks:
            top = np.maximum(np.abs(a[blk]), np.abs(a[blk] + float(k_max) * b[blk]))
            keep.append(np.flatnonzero(top.reshape(-1) >= floor) + blk.start * F)
        ids = np.concatenate(keep)
        g, _, _, _ = batch_minimum_gain(a.reshape(-1)[ids][None, :], b.reshape(-1)[ids][None, :],
                                        one, tol_db, k_max)
        gain, feasible = float(g[0]), False
    worst, row = -1.0, 0
    for blk in blocks:
        ratio = np.abs(a[blk] + gain * b[blk])
        k = int(np.argmax(ratio))
        if ratio.flat[k] > worst:
            worst, row = float(ratio.flat[k]), blk.start + k // F
    with np.errstate(divide="ignore"):
        rise = float(20.0 * np.log10(worst))
    return gain, feasible, rise, row


def common_monotone_gain(a: ComplexArray, b: ComplexArray, tol_db: float, k_max: float,
                         ) -> tuple[float, bool, float, int]:
    """The smallest K for which ``|H_v(f_j)| <= c·|H_v(f_i)|`` for every vehicle v and every
    pair f_i < f_j, with ``H_v = a[v] + K·b[v]`` (the ``monotone`` criterion of all rows).

    Returns
    -------
    (gain, feasible, rise_db, row)
    """
    m = monotone_gain(a, b, tol_db, k_max, start=8)
    return m.gain, m.feasible, m.rise_db, m.row


def _label(samples: Samples, i: int) -> str:
    if i == 0:
        return "nominal"
    k = i - 1
    parts = [] if samples.labels[k] == "base" else [samples.labels[k]]
    parts += [f"{key}={samples.values[k, j]:.6g}" for j, key in enumerate(samples.keys)]
    return " ".join(parts)


def _stacked(config: Config, spec: StudySpec, samples: Samples, speed: float,
             freq: FloatArray, block: int,
             ) -> tuple[ComplexArray, ComplexArray, FloatArray, BoolArray]:
    """ay/ayd parts, steady state and stability of every vehicle at one speed, under the
    nominal demand gains: (n_a, n_b, ay_steady, stable), vehicle 0 the nominal one."""
    dg = demand_gains(config.vehicle, speed)
    fixed = (np.array([dg.K_delta_d]), np.array([dg.K_theta_d]))
    parts_a, parts_b, steady, stable = [], [], [], []
    groups = [(np.array([0]), ParamSet.single(config.vehicle))]
    for pos, p in vehicle_groups(spec, samples):
        groups.append((pos + 1, p))
    order = np.concatenate([g[0] for g in groups])
    for _, p in groups:
        for start in range(0, p.size, block):
            sub = p.take(np.arange(start, min(start + block, p.size)))
            r = closed_loop_response(sub, [speed], freq, demand_gains=fixed, with_dfz=False)
            parts_a.append(r.ay_dtc[:, 0])
            parts_b.append(r.ay_per_gain[:, 0])
            steady.append(r.ay_steady[:, 0])
            stable.append(r.stable[:, 0])
    back = np.argsort(order, kind="stable")  # rows back in vehicle order
    return (np.concatenate(parts_a)[back], np.concatenate(parts_b)[back],
            np.concatenate(steady)[back], np.concatenate(stable)[back])


def worst_at(a: ComplexArray, b: ComplexArray, gain: float, monotone: bool,
             ) -> tuple[float, int]:
    """The worst ratio [dB] over every vehicle's bounds at ``gain``, and its row.

    Parameters
    ----------
    a, b : ndarray
        Complex, shape (V, F), each row divided by its reference (as :func:`common_gain`).
    gain : float
        Kδθ [rad/rad].
    monotone : bool
        Pair bounds |H(f_j)| <= c·|H(f_i)|, f_i < f_j (else |H| <= c).
    """
    mag = np.abs(a + gain * b)
    if monotone:
        run_min = np.minimum.accumulate(mag, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            mag = np.where(run_min[:, :-1] > 0, mag[:, 1:] / run_min[:, :-1],
                           np.where(mag[:, 1:] > 0, np.inf, 1.0))
    k = int(np.argmax(mag))
    with np.errstate(divide="ignore"):
        return float(20.0 * np.log10(mag.flat[k])), k // mag.shape[1]


def robust_schedule(config: Config, spec: StudySpec, samples: Samples | None = None,
                    block: int = 256,
                    progress: Callable[[int, int, str], None] | None = None) -> Robust:
    """The smallest gain at each speed that meets the criterion for every vehicle.

    Speeds with no common gain (or with a vehicle that turns against the demand or is
    unstable) are decided in the table by ``sweep.infeasible``: ``hold`` gives them the
    common gain of the nearest speed that has one (unlike one vehicle's sweep, which holds at
    the feasibility boundary: a common boundary would need a bisection on speed over every
    vehicle) (status ``held``; the table's
    ``criterion_excess_db`` is the worst over all vehicles at that gain), ``least-rise`` the
    common gain of least worst excess, ``fail`` (or ``hold`` with no such speed) leaves them
    ``infeasible`` (no table is written). The :class:`RobustRow` keeps the per-speed truth: the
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
    """
    s = config.sweep
    if s.criterion not in ("no-rise", "below-demand", "monotone"):  # pragma: no cover
        raise ConfigError("--robust", "sweep.criterion", f"unknown criterion {s.criterion}")
    if "coupled" in (config.vehicle.hydraulics.actuator, spec.base.vehicle.hydraulics.actuator):
        raise ConfigError("--robust", "hydraulics.actuator", "a robust schedule runs every "
                          "vehicle on the nominal demand gains, whose steady state moves with "
                          "Kδθ under the coupled tilt servo; the exact common gain is not "
                          "available there (use --actuator second-order or first-order)")
    samples = samples or sample(spec)
    freq = frequency_grid(s.band, s.points_per_decade)
    n_vehicles = samples.size + 1
    monotone = s.criterion == "monotone"
    found, reports, stacked = [], [], {}
    for step, speed in enumerate(s.speeds_ms, start=1):
        if progress is not None:
            progress(step, len(s.speeds_ms), f"{ms_to_kmh(speed):g} km/h, {n_vehicles} "
                     "vehicles")
        n_a, n_b, ay0, ok_model = _stacked(config, spec, samples, speed, freq, block)
        ref = np.abs(ay0) if s.criterion == "no-rise" else np.ones(n_vehicles)
        use = ok_model & (ref > 0)
        # Each vehicle's bounds |n_a + K·n_b| <= c·ref_v, divided by ref_v, stacked.
        scale = 1.0 / ref[use][:, None]
        a, b = n_a[use] * scale, n_b[use] * scale
        stacked[speed] = (a, b)
        solve = common_monotone_gain if monotone else common_gain
        gain, feasible, rise, worst = solve(a, b, s.tol, s.k_max)
        limiting = int(np.flatnonzero(use)[worst]) if use.any() else 0
        kmh = round(ms_to_kmh(speed), 9)
        steady_bad = np.flatnonzero(ok_model & (ay0 <= 0))
        unstable = np.flatnonzero(~ok_model)
        status = "ok" if feasible and steady_bad.size == 0 and unstable.size == 0 else \
            "infeasible"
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
        found.append((speed, kmh, gain, feasible, rise, limiting, status))
    # The sweep.infeasible policy over the speeds (nearest ok speed; a tie: the higher one).
    ok_speeds = [(sp, g) for sp, _, g, _, _, _, st in found if st == "ok"]
    rows, table = [], []
    for speed, kmh, gain, _, rise, limiting, status in found:
        t_gain, t_status, t_rise = gain, status, rise
        if status != "ok":
            if s.infeasible == "least-rise":
                t_status = "least-rise"
            elif s.infeasible == "hold" and ok_speeds:
                _, t_gain = min(ok_speeds, key=lambda o: (abs(o[0] - speed), -o[0]))
                t_rise, _ = worst_at(*stacked[speed], t_gain, monotone)
                t_status = "held"
                reports.append(f"{kmh:g} km/h: held (sweep.infeasible = hold) at the common "
                               f"gain {t_gain:.4g} of the nearest speed that has one; the "
                               f"worst vehicle exceeds the criterion there by "
                               f"{t_rise - s.tol:.3g} dB")
            else:
                why = ("no speed has a common gain, so there is none to hold"
                       if s.infeasible == "hold" else "sweep.infeasible = fail")
                reports.append(f"{kmh:g} km/h: left undecided ({why}); no table is written")
        table.append((t_gain, t_status, t_rise))
        rows.append((speed, kmh, gain, status, limiting, rise))
    nominal, schedule_rows_ = _nominal_rows(config, freq, table)
    out = tuple(RobustRow(speed_kmh=kmh, gain=gain, status=status, limiting_vehicle=limiting,
                          limiting_label=_label(samples, limiting),
                          excess_db=round(rise, 6) + 0.0, nominal_gain=float(nominal[j]),
                          table_gain=table[j][0], table_status=table[j][1])
                for j, (_, kmh, gain, status, limiting, rise) in enumerate(rows))
    schedule = Schedule(config=config, freq_hz=freq, rows=tuple(schedule_rows_),
                        reports=tuple(reports))
    return Robust(schedule=schedule, rows=out, n_vehicles=n_vehicles,
                  study_digest=spec.digest())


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
                         [st for _, st, _ in table], [e for _, _, e in table])
    return d.gain, rows
