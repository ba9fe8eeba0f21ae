"""What one run of the non-linear model achieved: the numbers section 7 of the paper reads off
its time-domain figures (overshoot and settling of ay, inner wheel load, load transfer,
counter-steer, actuator energy, wheel lift).

Everything is computed from the arrays of a :class:`~tiltgain.nonlinear.trajectory.Trajectory`,
whose samples may be spaced unevenly (an adaptive ODE solver). Durations and energies use the
trapezoid rule throughout; for a condition that holds at some samples and not at others
(counter-steer, wheel lift) the trapezoid rule gives each sample the time from the midpoint of
the interval before it to the midpoint of the interval after it (half an interval at either end
of the run), so a condition that starts or stops between two samples is timed to within half
their spacing. ``docs/manoeuvres.md`` defines every metric.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .manoeuvre import Manoeuvre
from .trajectory import Trajectory

FINAL_WINDOW = 0.25
"""Length of the end of the run over which ``final_ay`` is averaged [s]."""

SETTLING_BAND = 0.05
"""Half-width of the settling band, as a fraction of ``|final_ay|`` [1]."""

COUNTER_STEER_THRESHOLD = 0.01
"""Counter-steer counts only where ``|delta_d|`` exceeds this fraction of ``max|delta_d|`` [1]."""


def _m(unit: str, doc: str, key: str = "") -> Any:
    """Declare a metric field with its unit, meaning and (if not its name) its JSON key."""
    return field(metadata={"unit": unit, "doc": doc, "key": key})


@dataclass(frozen=True)
class Metrics:
    """The metrics of one run. Units in brackets; None where a metric does not apply.

    Attributes
    ----------
    label : str
        How the gain was chosen, copied from the trajectory.
    K_dtheta : float
        Steering gain Kδθ of the run [rad/rad], copied from the trajectory (``k_dtheta`` in
        metrics.json).
    peak_ay : float
        max |ay| [m/s²].
    final_ay : float or None
        Time-average of ay over the last 0.25 s [m/s²]; only when the demand ends on a
        non-zero constant.
    ay_overshoot_pct : float or None
        100·(max of ay·sign(final demand) − |final_ay|)/|final_ay|, floored at 0 [%].
    settling_time_s : float or None
        From :meth:`Manoeuvre.settled_from` until ay stays within ±5% of final_ay [s].
    min_inner_wheel_load : float
        Smallest rear wheel load over the run [N].
    inner_wheel : str
        ``"left"`` or ``"right"``: the rear wheel that had it.
    peak_dfz : float
        max |ΔFz| [N].
    counter_steer_s : float
        Time the front wheel is steered against its demand, δf·δd < 0 with |δd| above 1% of
        max|δd| [s].
    actuator_energy_kj : float
        Work the actuator puts into the cabin, ∫ max(power, 0) dt [kJ].
    supply_energy_kj : float
        Energy drawn from the hydraulic supply, ∫ Ps·max(Q_s, 0) dt [kJ]: the actuator's work
        plus what the valve throttles away.
    wheel_lifted : bool
        Whether a rear wheel left the ground.
    lift_time_s : float
        Time with at least one rear wheel off the ground [s].
    rolled_over : bool
        Whether the vehicle rolled over (the run then ends early).
    roll_over_time_s : float or None
        When it did [s].
    """

    label: str = _m("", "how the gain was chosen")
    K_dtheta: float = _m("rad/rad", "steering gain K_dtheta", key="k_dtheta")
    peak_ay: float = _m("m/s^2", "peak |a_y|")
    final_ay: float | None = _m("m/s^2", "mean a_y over the last 0.25 s")
    ay_overshoot_pct: float | None = _m("%", "overshoot of a_y beyond final_ay")
    settling_time_s: float | None = _m("s", "time for a_y to stay within 5% of final_ay")
    min_inner_wheel_load: float = _m("N", "smallest rear wheel load")
    inner_wheel: str = _m("", "rear wheel with the smallest load")
    peak_dfz: float = _m("N", "peak |dF_z| (rear load transfer)")
    counter_steer_s: float = _m("s", "time steered against the steer demand")
    actuator_energy_kj: float = _m("kJ", "work the actuator puts into the cabin")
    supply_energy_kj: float = _m("kJ", "energy drawn from the hydraulic supply (trapezoid rule"
                                 " over the samples: docs/nonlinear.md)")
    wheel_lifted: bool = _m("", "whether a rear wheel lifted")
    lift_time_s: float = _m("s", "time with a rear wheel lifted")
    rolled_over: bool = _m("", "whether the vehicle rolled over")
    roll_over_time_s: float | None = _m("s", "when it rolled over")

    def to_dict(self) -> dict[str, Any]:
        """The metrics as JSON-ready values (str, float, bool or None), in field order."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, (bool, np.bool_)):
                value = bool(value)
            elif value is not None and not isinstance(value, str):
                value = float(value)
            out[f.metadata["key"] or f.name] = value
        return out

    @classmethod
    def units(cls) -> dict[str, str]:
        """The unit of every field (``""`` for texts, flags and plain numbers)."""
        return {f.metadata["key"] or f.name: f.metadata["unit"] for f in dataclasses.fields(cls)}


# --------------------------------------------------------------------------------------------
# Small pure functions of sampled signals.


def sample_weights(t: np.ndarray) -> np.ndarray:
    """Trapezoid weights of the samples [s]: ``sum(w·y)`` is the trapezoid integral of ``y``.

    Each sample stands for the time from the midpoint before it to the midpoint after it; the
    first and last samples for half an interval.
    """
    dt = np.diff(t)
    w = np.zeros(len(t))
    w[:-1] += dt / 2
    w[1:] += dt / 2
    return w


def time_where(t: np.ndarray, condition: np.ndarray) -> float:
    """Total time [s] where ``condition`` holds (trapezoid rule on the indicator)."""
    return float(np.sum(sample_weights(t)[np.asarray(condition, dtype=bool)]))


def trapezoid(t: np.ndarray, y: np.ndarray) -> float:
    """Trapezoid integral of ``y`` over ``t`` [unit of y · s]."""
    return float(np.sum(sample_weights(t) * y))


def window_mean(t: np.ndarray, y: np.ndarray, width: float) -> float:
    """Time-average of ``y`` over the last ``width`` seconds (the whole run if shorter).

    The window starts between samples in general; ``y`` is interpolated linearly there.
    """
    t0 = max(float(t[0]), float(t[-1]) - width)
    i = int(np.searchsorted(t, t0, side="right"))
    tt = np.concatenate(([t0], t[i:]))
    yy = np.concatenate(([np.interp(t0, t, y)], y[i:]))
    span = tt[-1] - tt[0]
    if span <= 0:
        return float(y[-1])
    return float(trapezoid(tt, yy) / span)


def overshoot_pct(y: np.ndarray, final: float, direction: float) -> float | None:
    """100·(max(y·direction) − |final|)/|final|, floored at 0 [%]; None when final is 0."""
    if final == 0:
        return None
    peak = float(np.max(y * np.sign(direction)))
    return max(0.0, 100.0 * (peak - abs(final)) / abs(final))


def settling_time(t: np.ndarray, y: np.ndarray, target: float, t_from: float,
                  band: float = SETTLING_BAND) -> float | None:
    """Time from ``t_from`` until ``y`` stays within ±band·|target| of ``target`` [s].

    0 when ``y`` is within the band at every sample from ``t_from`` on; None when it is
    outside at the last sample, when no sample is at or after ``t_from``, or when target is 0.
    Where ``y`` last enters the band, the crossing of the band edge is interpolated linearly
    between the two samples.
    """
    if target == 0:
        return None
    tol = band * abs(target)
    keep = t >= t_from
    tt, yy = t[keep], y[keep]
    if tt.size == 0:
        return None
    outside = np.abs(yy - target) > tol
    if outside[-1]:
        return None
    if not outside.any():
        return 0.0
    k = int(np.nonzero(outside)[0][-1])
    edge = target + tol if yy[k] > target else target - tol
    frac = (yy[k] - edge) / (yy[k] - yy[k + 1])
    return float(tt[k] + frac * (tt[k + 1] - tt[k]) - t_from)


def inner_wheel(t: np.ndarray, left: np.ndarray, right: np.ndarray) -> tuple[float, str]:
    """The smallest rear wheel load [N] and which wheel had it.

    On a tie the wheel that reached the minimum first is named (``"left"`` if both at once).
    """
    i_left, i_right = int(np.argmin(left)), int(np.argmin(right))
    lo_left, lo_right = float(left[i_left]), float(right[i_right])
    if lo_right < lo_left or (lo_right == lo_left and i_right < i_left):
        return lo_right, "right"
    return lo_left, "left"


def counter_steer_time(t: np.ndarray, delta_d: np.ndarray, delta_f: np.ndarray,
                       threshold: float = COUNTER_STEER_THRESHOLD) -> float:
    """Time [s] where δf·δd < 0 while |δd| > threshold·max|δd|."""
    big = np.abs(delta_d) > threshold * float(np.max(np.abs(delta_d)))
    return time_where(t, (delta_f * delta_d < 0) & big)


# --------------------------------------------------------------------------------------------
# The metrics of a run.

_USED = ("t", "a_y", "delta_d", "delta_f", "F_z_left", "F_z_right", "F_z_left_free",
         "F_z_right_free", "dF_z", "power", "Q_s")


def _checked_arrays(traj: Trajectory) -> dict[str, np.ndarray]:
    """The arrays the metrics use, as floats; refuses a trajectory they cannot be taken of."""
    arrays = {name: np.asarray(getattr(traj, name), dtype=float) for name in _USED}
    t = arrays["t"]
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"trajectory '{traj.label}' needs at least two samples, got {t.size}")
    for name, values in arrays.items():
        if values.shape != t.shape:
            raise ValueError(f"trajectory '{traj.label}': {name} has shape {values.shape}, "
                             f"t has {t.shape}")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"trajectory '{traj.label}': {name} is not finite everywhere")
    if not np.all(np.diff(t) > 0):
        raise ValueError(f"trajectory '{traj.label}': t must be strictly increasing")
    return arrays


def manoeuvre_metrics(traj: Trajectory, manoeuvre: Manoeuvre) -> Metrics:
    """The metrics of one run of ``manoeuvre`` (see :class:`Metrics` and the module docstring).

    Parameters
    ----------
    traj : Trajectory
        The run; ``t`` strictly increasing, at least two samples, every used array finite.
    manoeuvre : Manoeuvre
        What the run was driven with; its final demand decides whether overshoot and settling
        apply (only when it ends on a non-zero constant).

    Returns
    -------
    Metrics

    Raises
    ------
    ValueError
        If the trajectory's arrays cannot be used (too short, mismatched, non-finite, time not
        increasing): a bug of the simulation, not of the user's input.
    """
    a = _checked_arrays(traj)
    t, a_y = a["t"], a["a_y"]

    final_demand = manoeuvre.final_value()
    final_ay = overshoot = settling = None
    if final_demand is not None and final_demand != 0 and traj.rolled_over_at is None:
        final_ay = window_mean(t, a_y, FINAL_WINDOW)
        overshoot = overshoot_pct(a_y, final_ay, final_demand)
        settling = settling_time(t, a_y, final_ay,
                                 manoeuvre.settled_from())  # type: ignore[arg-type]

    load, wheel = inner_wheel(t, a["F_z_left"], a["F_z_right"])
    lifted = np.asarray(traj.lifted_left, dtype=bool) | np.asarray(traj.lifted_right, dtype=bool)
    return Metrics(
        label=traj.label,
        K_dtheta=float(traj.gains.K_dtheta),
        peak_ay=float(np.max(np.abs(a_y))),
        final_ay=final_ay,
        ay_overshoot_pct=overshoot,
        settling_time_s=settling,
        min_inner_wheel_load=load,
        inner_wheel=wheel,
        peak_dfz=float(np.max(np.abs(a["dF_z"]))),
        counter_steer_s=counter_steer_time(t, a["delta_d"], a["delta_f"]),
        actuator_energy_kj=trapezoid(t, np.maximum(a["power"], 0.0)) / 1000.0,
        supply_energy_kj=traj.supply_pressure * trapezoid(t, np.maximum(a["Q_s"], 0.0)) / 1000.0,
        wheel_lifted=bool(lifted.any()),
        lift_time_s=time_where(t, lifted),
        rolled_over=traj.rolled_over_at is not None,
        roll_over_time_s=traj.rolled_over_at,
    )
