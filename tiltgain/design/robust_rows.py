"""The rows of a robust schedule: every sampled vehicle's criterion at one speed stacked, the
smallest gain they have in common, why a speed has none, and the robust feasibility
boundaries (:func:`tiltgain.design.robust.robust_schedule` uses them). No I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ..config import Config
from ..errors import ConfigError
from ..linear.controller import controller_gains, demand_gains
from ..linear.param_set import FloatArray, ParamSet
from ..linear.rational import BoolArray
from ..linear.response import open_loop
from ..linear.tilt_actuator import actuator_model
from ..linear.vehicle_system import Blocks, model_blocks, steering_loop
from ..units import kmh_to_ms
from .common import (
    common_fractional_gain,
    common_gain,
    common_monotone_gain,
    fractional_bounds,
    worst_at,
)
from .feasibility import TOLERANCE_KMH, Boundary
from .optimiser import IntArray
from .rowsolve import (
    Rows,
)
from .sampling import Samples, StudySpec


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


def _stacked(config: Config, spec: StudySpec, samples: Samples, speed: float,
             freq: FloatArray, block: int) -> tuple[Rows, Callable[[float], BoolArray]]:
    """ay/ayd of every vehicle at one speed under the table's demand gains, one row each,
    vehicle 0 the nominal one.

    The table holds the nominal vehicle's Kδd and Kθd; under the ``coupled`` servo the
    compensated law's Kδd is affine in Kδθ (:func:`~tiltgain.linear.controller.controller_gains`),
    so every vehicle runs ``Kδd0 + Kδθ·Kδd1`` of the nominal vehicle and its closed loop is
    linear-fractional in Kδθ. Also returned: whether each vehicle's steering loop through the
    coupled servo is stable at a gain (:func:`~tiltgain.linear.vehicle_system.steering_loop`;
    all True on the other servos)."""
    nominal = config.vehicle
    dg = demand_gains(nominal, speed)
    per_gain = controller_gains(nominal, speed, 1.0).K_delta_d - dg.K_delta_d
    parts: list[Rows] = []
    loops: list[Blocks] = []
    groups = [(np.array([0]), ParamSet.single(nominal))]
    for pos, p in vehicle_groups(spec, samples):
        groups.append((pos + 1, p))
    servos = {actuator_model(p) for _, p in groups}
    if len(servos) > 1:
        raise ConfigError("--robust", "hydraulics.actuator", "the study's vehicles use "
                          f"different tilt servo models ({', '.join(sorted(servos))}); a "
                          "robust schedule needs one (set it in the variant files or with "
                          "--actuator)")
    order = np.concatenate([g[0] for g in groups])
    v = np.array([speed])
    for _, p in groups:
        for start in range(0, p.size, block):
            sub = p.take(np.arange(start, min(start + block, p.size)))
            ol = open_loop(model_blocks(sub, v), freq, with_dfz=False)
            shape = (sub.size, 1)
            with np.errstate(all="ignore"):
                cl = ol.closed_loop(np.full(shape, dg.K_delta_d), np.full(shape, dg.K_theta_d),
                                    with_dfz=False,
                                    K_delta_d_per_gain=None if ol.ts is None
                                    else np.full(shape, per_gain))
            parts.append(Rows.of(cl, np.broadcast_to(ol.stable, shape)))
            loops.append(ol.blocks)
    back = np.argsort(order, kind="stable")  # rows back in vehicle order

    def loop_stable(gain: float) -> BoolArray:
        ok = [np.broadcast_to(steering_loop(b, np.full((r.steady.size, 1), gain))[0],
                              (r.steady.size,)) for b, r in zip(loops, parts, strict=True)]
        return np.asarray(np.concatenate(ok)[back])

    def joined(get: Callable[[Rows], Any]) -> Any:
        return np.concatenate([get(r) for r in parts])[back]

    n = back.size
    if parts[0].c is None:
        return Rows(a=joined(lambda r: r.a), b=joined(lambda r: r.b),
                    steady=joined(lambda r: r.steady), stable=joined(lambda r: r.stable),
                    shape=(n, 1)), loop_stable
    return Rows(a=joined(lambda r: r.a), b=joined(lambda r: r.b),
                steady=joined(lambda r: r.steady), stable=joined(lambda r: r.stable),
                shape=(n, 1), c=joined(lambda r: r.c),
                steady_varies=joined(lambda r: r.steady_varies),
                steady_parts=(joined(lambda r: _steady_parts(r)[0]),
                              joined(lambda r: _steady_parts(r)[1]))), loop_stable


def _steady_parts(r: Rows) -> tuple[FloatArray, FloatArray]:
    assert r.steady_parts is not None
    return r.steady_parts


def _common(config: Config, rows: Rows,
            ) -> tuple[float, bool, float, int, Callable[[float], float], BoolArray]:
    """The common gain of the usable rows at one speed (:mod:`.common`): (gain, feasible,
    worst ratio [dB], limiting row, the worst ratio [dB] at another gain, the rows used)."""
    s = config.sweep
    monotone = s.criterion == "monotone"
    n_vehicles = rows.steady.size
    ay0, ok_model = rows.steady, rows.stable
    ref = np.abs(ay0) if s.criterion == "no-rise" else np.ones(n_vehicles)
    use = ok_model & (ref > 0)
    idx = np.flatnonzero(use)
    if rows.c is None:
        # Each vehicle's bounds |n_a + K·n_b| <= c·ref_v, divided by ref_v, stacked.
        scale = 1.0 / ref[use][:, None]
        a, b = rows.a[use] * scale, rows.b[use] * scale
        solve = common_monotone_gain if monotone else common_gain
        gain, feasible, rise, worst = solve(a, b, s.tol, s.k_max)
        return (gain, feasible, rise, worst, lambda g: worst_at(a, b, g, monotone)[0], use)
    if monotone:
        a, b, e = rows.a[idx], rows.b[idx], rows.c[idx]
        gain, feasible, rise, worst = common_monotone_gain(a, b, s.tol, s.k_max, e=e)
        return (gain, feasible, rise, worst, lambda g: worst_at(a, b, g, True, e)[0], use)
    gain, feasible, rise, worst = common_fractional_gain(
        fractional_bounds(rows, s.criterion, idx), idx.size, s.tol, s.k_max)

    def at(g: float) -> float:   # the bounds again: kept only as the rows, a third the size
        with np.errstate(divide="ignore"):
            return float(20.0 * np.log10(np.max(
                fractional_bounds(rows, s.criterion, idx).ratio(g))))

    return gain, feasible, rise, worst, at, use


def _row_state(rows_v: Rows, loop_stable: Callable[[float], BoolArray], gain: float,
               feasible: bool) -> tuple[IntArray, IntArray, IntArray, str]:
    """Why a speed's common gain is not ``ok``: the vehicles that turn against the demand at
    it, those whose model is unstable, those whose steering loop is unstable, and the status
    (``ok`` when none and the gain is feasible, else ``infeasible``)."""
    ok_model = rows_v.stable
    n = rows_v.steady.size
    # the steady state at the common gain (under coupled it moves with Kδθ)
    steady_bad = np.flatnonzero(ok_model & (rows_v.steady_at(np.full(n, gain)) <= 0))
    unstable = np.flatnonzero(~ok_model)
    loop_bad = np.flatnonzero(ok_model & ~loop_stable(gain))
    status = "ok" if (feasible and steady_bad.size == 0 and unstable.size == 0
                      and loop_bad.size == 0) else "infeasible"
    return steady_bad, unstable, loop_bad, status


def _robust_boundaries(config: Config, spec: StudySpec, samples: Samples, kmh: list[float],
                       ok: list[bool], freq: FloatArray, block: int) -> tuple[Boundary, ...]:
    """The robust feasibility boundaries next to the table's rows: between every ``ok`` row
    and a neighbouring row that is not, the speed where a common gain starts (or stops)
    existing, by bisection on the :data:`~.feasibility.TOLERANCE_KMH` lattice, as
    :mod:`.boundary` finds one vehicle's V*: where the robust status changes once between
    the two rows, the final lattice step, and so the boundary and its gain, are the same
    whatever the table's other speeds. The gain is the smallest common gain at the feasible
    end (``Boundary.gain``; K* of one vehicle is its least-rise gain there, which differs
    from it by at most the width of the admissible set at that speed)."""
    s = config.sweep
    cache: dict[int, tuple[bool, float, float]] = {}

    def at(step: int) -> tuple[bool, float, float]:
        if step not in cache:
            speed = float(kmh_to_ms(step * TOLERANCE_KMH))
            rows_v, loop_stable = _stacked(config, spec, samples, speed, freq, block)
            gain, feasible, rise, _, _, _ = _common(config, rows_v)
            status = _row_state(rows_v, loop_stable, gain, feasible)[3]
            cache[step] = (status == "ok", gain, rise)
        return cache[step]

    found: list[Boundary] = []
    for j, row_ok in enumerate(ok):
        if not row_ok:
            continue
        for k in (j - 1, j + 1):
            if not 0 <= k < len(ok) or ok[k]:
                continue
            below = k < j      # infeasible below this ok row: a lower boundary
            bad = int((math.floor if below else math.ceil)(kmh[k] / TOLERANCE_KMH))
            good = int((math.ceil if below else math.floor)(kmh[j] / TOLERANCE_KMH))
            while abs(good - bad) > 1:
                mid = (bad + good) // 2
                if at(mid)[0]:
                    good = mid
                else:
                    bad = mid
            _, gain, rise = at(good)
            b = Boundary(speed_kmh=good * TOLERANCE_KMH, other_kmh=bad * TOLERANCE_KMH,
                         gain=gain, excess_db=round(rise - s.tol, 6) + 0.0,
                         infeasible_side="below" if below else "above")
            if b not in found:
                found.append(b)
    return tuple(sorted(found, key=lambda x: x.speed_kmh))
