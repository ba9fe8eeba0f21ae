"""What the commands print on the terminal: tables of results and the list of files written.

Every function returns text; the commands echo it. Nothing here computes a result.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..units import ms_to_kmh

__all__ = ["schedule_table", "metrics_table", "roll_over_notes", "comparison_table",
           "files_written", "robust_table"]


def files_written(out: Path, names: Sequence[str]) -> str:
    """``out/a, out/b and 12 Bode plots out/bode_*kmh.png``."""
    bode = [n for n in names if n.startswith("bode_")]
    rest = [n for n in names if not n.startswith("bode_")]
    text = ", ".join(str(out / n) for n in rest)
    if bode:
        text += f" and {len(bode)} Bode plots {out / 'bode_*kmh.png'}"
    return text


def schedule_table(schedule: Any) -> str:
    """The sweep's table: speed, Kδθ, status, criterion excess and peak load transfer of DTC
    and SDTC."""
    from ..design.sweep import DTC_DESCRIPTION

    c = schedule.config
    lines = [f"{c.name}: {c.sweep.criterion} criterion, {c.vehicle.controller.steer_demand} "
             f"steer demand, {c.sweep.band[0]:g}-{c.sweep.band[1]:g} Hz, rows that miss it: "
             f"{c.sweep.infeasible}",
             f"{'speed':>7}  {'K_dtheta':>8}  {'status':<10}  {'excess':>7}  "
             f"{'peak |dFz/ayd| [N/(m/s^2)]':>28}",
             f"{'[km/h]':>7}  {'[rad/rad]':>8}  {'':<10}  {'[dB]':>7}  "
             f"{'DTC':>9} {'SDTC':>9} {'ratio':>7}"]
    for r in schedule.rows:
        excess = max(r.criterion_excess_db - c.sweep.tol, 0.0)
        lines.append(f"{r.speed_kmh:>7g}  {r.K_dtheta:>9.4f}  {r.status:<10}  {excess:>7.3f}  "
                     f"{r.dfz_peak_dtc:>9.1f} {r.dfz_peak:>9.1f} {r.load_transfer_ratio:>7.3f}")
    check = getattr(schedule, "check", None)
    if check is not None:
        lines.append(f"between breakpoints (every {check.step_kmh:g} km/h): {check.summary()}")
    lines.append(f"{DTC_DESCRIPTION}; SDTC: {c.vehicle.controller.steer_demand} steer demand "
                 "with the scheduled Kδθ")
    return "\n".join(lines)


def _lift_text(m: Any) -> str:
    if m.rolled_over:
        return "ROLLED"
    return "yes" if m.wheel_lifted else "no"


def metrics_table(name: str, speed: float, metrics: Sequence[Any]) -> str:
    """One line of metrics per run of a manoeuvre at ``speed`` [m/s]."""

    def show(x: float | None, fmt: str) -> str:
        return "-" if x is None else format(x, fmt)

    lines = [f"{name} at {ms_to_kmh(speed):g} km/h",
             f"{'run':<28} {'peak ay':>8} {'overshoot':>9} {'min inner':>9} {'peak dFz':>8} "
             f"{'counter':>8} {'work':>6} {'supply':>6} {'lifted':>6}",
             f"{'':<28} {'[m/s^2]':>8} {'[%]':>9} {'load [N]':>9} {'[N]':>8} "
             f"{'steer [s]':>8} {'[kJ]':>6} {'[kJ]':>6}"]
    for m in metrics:
        lines.append(f"{m.label:<28} {m.peak_ay:>8.2f} {show(m.ay_overshoot_pct, '9.1f'):>9} "
                     f"{m.min_inner_wheel_load:>9.0f} {m.peak_dfz:>8.0f} "
                     f"{m.counter_steer_s:>8.2f} {m.actuator_energy_kj:>6.2f} "
                     f"{m.supply_energy_kj:>6.2f} {_lift_text(m):>6}")
    return "\n".join(lines)


def roll_over_notes(metrics: Sequence[Any]) -> list[str]:
    """A note for every run that rolled over."""
    return [f"{m.label}: the vehicle rolls over at {m.roll_over_time_s:.2f} s (the rear module "
            "passed its stability angle); the run stops there"
            for m in metrics if m.rolled_over]


def comparison_table(config: Any, comparison: Any) -> str:
    """Normalised RMS errors of the three chirps and the tilt-lag fit."""
    c = comparison
    lines = [f"{config.name}: linear against non-linear model at {ms_to_kmh(c.speed):g} km/h "
             "(normalised RMS error)",
             f"{'chirp':<10} {'ay':>7} {'dFz':>7} {'tilt':>7}"]
    for case in c.cases:
        lines.append(f"{case.name:<10} " + " ".join(
            f"{'-' if math.isnan(case.nrms[k]) else format(case.nrms[k], '.3f'):>7}"
            for k in ("a_y", "dF_z", "theta")))
    for name, when in c.rolled_over.items():
        lines.append(f"{name}: the non-linear vehicle rolls over at {when:.2f} s; both models "
                     f"are compared over 0-{when:.2f} s only")
    fit = c.tilt_fit
    lines.append(f"tilt lag: eq 57 gives tau = {fit.tau_eq57:.3f} s; the non-linear tilt "
                 f"response is fitted best by tau = {fit.tau_best:.3f} s "
                 f"(NRMS {fit.nrms_best:.3f})")
    return "\n".join(lines)


def robust_table(robust: Any) -> str:
    """Per speed of a robust schedule: the common gain, the nominal one and the limiting
    vehicle."""
    lines = [f"robust over {robust.n_vehicles} vehicles (the nominal one and the study's "
             f"samples; nominal demand gains on all)",
             f"{'speed':>7}  {'K_dtheta':>8}  {'nominal':>8}  {'status':<10}  limited by",
             f"{'[km/h]':>7}  {'[rad/rad]':>8}  {'[rad/rad]':>8}"]
    for r in robust.rows:
        table = (f"  (table: {r.table_status} {r.table_gain:.4f})"
                 if r.table_status != r.status else "")
        lines.append(f"{r.speed_kmh:>7g}  {r.gain:>9.4f} {r.nominal_gain:>9.4f}  "
                     f"{r.status:<10}  #{r.limiting_vehicle} {r.limiting_label}{table}")
    return "\n".join(lines)
