"""What the commands print on the terminal: tables of results, notes and the files written.

Every function returns text; the commands echo it. Nothing here computes a result: each
works on what a workflow returned (:mod:`tiltgain.workflows`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ..units import ms_to_kmh

if TYPE_CHECKING:  # the commands import this module before numpy: types only
    from ..config import Config
    from ..design.robust import Robust
    from ..design.sensitivity import Sensitivity
    from ..design.sweep import Schedule
    from ..linear.controller import GainTable
    from ..nonlinear.compare import ModelComparison
    from ..nonlinear.metrics import Metrics
    from ..workflows.study import StudyRun

__all__ = ["schedule_table", "metrics_table", "roll_over_notes", "comparison_table",
           "files_written", "robust_table", "undecided_text", "strict_failure",
           "outside_schedule_note", "sensitivity_table", "sensitivity_notes", "study_table"]


def files_written(out: Path, names: Sequence[str]) -> str:
    """``out/a, out/b and 12 Bode plots out/bode_*kmh.png``."""
    bode = [n for n in names if n.startswith("bode_")]
    rest = [n for n in names if not n.startswith("bode_")]
    text = ", ".join(str(out / n) for n in rest)
    if bode:
        text += f" and {len(bode)} Bode plots {out / 'bode_*kmh.png'}"
    return text


def schedule_table(schedule: Schedule) -> str:
    """The sweep's table: speed, Kδθ, status, criterion excess and peak load transfer of DTC
    and SDTC."""
    from ..design.sweep import DTC_DESCRIPTION

    c = schedule.config
    lines = [f"{c.name}: {c.sweep.criterion} criterion, {c.vehicle.controller.steer_demand} "
             f"steer demand, {c.vehicle.hydraulics.actuator} tilt servo, {c.sweep.band[0]:g}-"
             f"{c.sweep.band[1]:g} Hz, rows that miss it: {c.sweep.infeasible}",
             f"{'speed':>7}  {'K_dtheta':>8}  {'status':<10}  {'excess':>7}  "
             f"{'peak |dFz/ayd| [N/(m/s^2)]':>28}",
             f"{'[km/h]':>7}  {'[rad/rad]':>8}  {'':<10}  {'[dB]':>7}  "
             f"{'DTC':>9} {'SDTC':>9} {'ratio':>7}"]
    for r in schedule.rows:
        excess = max(r.criterion_excess_db - c.sweep.tol, 0.0)
        lines.append(f"{r.speed_kmh:>7g}  {r.K_dtheta:>9.4f}  {r.status:<10}  {excess:>7.3f}  "
                     f"{r.dfz_peak_dtc:>9.1f} {r.dfz_peak:>9.1f} {r.load_transfer_ratio:>7.3f}")
    lines.append(schedule.feasible_from.text())
    check = getattr(schedule, "check", None)
    if check is not None:
        lines.append(f"between breakpoints (every {check.step_kmh:g} km/h): {check.summary()}")
    lines.append(f"{DTC_DESCRIPTION}; SDTC: {c.vehicle.controller.steer_demand} steer demand "
                 "with the scheduled Kδθ")
    return "\n".join(lines)


def _lift_text(m: Metrics) -> str:
    if m.rolled_over:
        return "ROLLED"
    return "yes" if m.wheel_lifted else "no"


def metrics_table(name: str, speed: float, metrics: Sequence[Metrics]) -> str:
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


def roll_over_notes(metrics: Sequence[Metrics]) -> list[str]:
    """A note for every run that rolled over."""
    return [f"{m.label}: the vehicle rolls over at {m.roll_over_time_s:.2f} s (the rear module "
            "passed its stability angle); the run stops there"
            for m in metrics if m.rolled_over]


def comparison_table(config: Config, comparison: ModelComparison) -> str:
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


def robust_table(robust: Robust) -> str:
    """Per speed of a robust schedule: the common gain, the nominal one and the limiting
    vehicle."""
    left = sum(n for _, n in robust.left_out)
    lines = [f"robust over {robust.n_vehicles} vehicles (the nominal one and the study's "
             f"samples{f' that are vehicles, {left} left out' if left else ''}; nominal demand "
             "gains on all)",
             f"{'speed':>7}  {'K_dtheta':>8}  {'nominal':>8}  {'status':<10}  limited by",
             f"{'[km/h]':>7}  {'[rad/rad]':>8}  {'[rad/rad]':>8}"]
    for r in robust.rows:
        table = (f"  (table: {r.table_status} {r.table_gain:.4f})"
                 if r.table_status != r.status else "")
        lines.append(f"{r.speed_kmh:>7g}  {r.gain:>9.4f} {r.nominal_gain:>9.4f}  "
                     f"{r.status:<10}  #{r.limiting_vehicle} {r.limiting_label}{table}")
    return "\n".join(lines)


def undecided_text(schedule: Schedule) -> str:
    """Why rows are left undecided (exit 1): the policy fails them, or there is nothing to hold."""
    n, total = len(schedule.undecided), len(schedule.rows)
    if schedule.config.sweep.infeasible == "hold":
        why = ("no speed meets it (the table's, or 5, 10, ... 400 km/h), so there is no gain "
               "to hold (--infeasible least-rise keeps the least-rise gains)")
    else:
        why = "sweep.infeasible is 'fail' (--infeasible hold or least-rise decides them)"
    return f"{n} of {total} speeds have no gain that meets the criterion and {why}"


def strict_failure(schedule: Schedule) -> str | None:
    """What ``sweep --strict`` fails on: rows that do not meet the criterion, or the
    interpolated schedule failing between rows that do; None when it passes."""
    between_fails = schedule.check is not None and not schedule.check.passes
    if schedule.all_ok and not between_fails:
        return None
    bad = sum(r.status != "ok" for r in schedule.rows)
    what = f"{bad} of {len(schedule.rows)} speeds do not meet the criterion"
    check = schedule.check
    if check is not None and between_fails:
        what += "; the interpolated schedule fails between rows that meet it"
        if bool((check.steady_off & check.in_ok_span).any()):
            speed, worst = check.worst_steady_state()
            what += (f" (its steady-state ay/ayd is off 1 by more than "
                     f"{check.steady_state_tol:g}, worst {worst:.3g} at {speed:g} km/h)")
    return what


def outside_schedule_note(table: GainTable, speed_kmh: float) -> str | None:
    """The note when ``--speed`` [km/h] lies outside a schedule's speeds (the end rows' gains
    are used, held constant as the C header does); None inside."""
    lo, hi = (round(ms_to_kmh(float(x)), 6) for x in (table.speeds[0], table.speeds[-1]))
    if lo <= speed_kmh <= hi:
        return None
    end = "first" if speed_kmh < lo else "last"
    return (f"--speed {speed_kmh:g} km/h is outside the schedule's speeds ({lo:g}-{hi:g} "
            f"km/h): the gains of its {end} row are used, held constant as the C header does")


def sensitivity_table(sens: Sensitivity, top: int) -> str:
    """The ``top`` most influential parameters' elasticities [%/%] at each speed."""
    speeds = [ms_to_kmh(v) for v in sens.speeds]
    lines = [f"{sens.config.name}: elasticity of K_dtheta [%/%] (* assumed value)",
             f"{'parameter':<24}" + "".join(f"{v:>7g}" for v in speeds)]
    for p in range(min(top, len(sens.keys))):
        mark = "*" if sens.assumed[p] else " "
        lines.append(f"{mark}{sens.keys[p]:<23}" + "".join(
            f"{(x if abs(x) >= 0.005 else 0.0):>7.2f}" for x in sens.elasticity[p]))
    zero = sum(1 for x in sens.influence if x == 0)
    lines.append(f"({len(sens.keys) - min(top, len(sens.keys))} more in the table; {zero} "
                 "parameters have no effect on the linear gain)")
    return "\n".join(lines)


def sensitivity_notes(sens: Sensitivity) -> list[str]:
    """Notes on the cells where the two step sizes disagree or a perturbed vehicle is
    unstable."""
    notes = []
    status = dict(zip((float(v) for v in sens.speeds), sens.status, strict=True))
    every = sens.disagreements()
    bad = [d for d in every if status[d[1]] != "held"]
    if bad:
        where = ", ".join(f"{k} at {ms_to_kmh(v):g} km/h" for k, v, _, _ in bad[:6])
        more = f" and {len(bad) - 6} more" if len(bad) > 6 else ""
        notes.append(f"the two step sizes disagree for {where}{more} (the gain is not "
                     "smooth there: its limiting frequency jumps, or the row is infeasible)")
    held = len(every) - len(bad)
    if held:
        rows = ", ".join(f"{ms_to_kmh(v):g}" for v, st in status.items() if st == "held")
        notes.append(f"on the held rows ({rows} km/h) the two step sizes disagree in {held} "
                     "cells: K* follows V*, which is found to 2^-12 km/h, so the "
                     "1e-4 step resolves it coarsely (the 1e-3 step reported is ~10 times finer)")
    undecided = [f"{ms_to_kmh(v):g}" for v, st in status.items() if st == "infeasible"]
    if undecided:
        notes.append(f"at {', '.join(undecided)} km/h no gain meets the criterion and the row is "
                     "left undecided (no table holds a gain there): the elasticity is that of "
                     "the least-rise gain")
    unstable = sens.unstable_cells()
    if unstable:
        where = ", ".join(f"{k} at {ms_to_kmh(v):g} km/h" for k, v in unstable[:6])
        more = f" and {len(unstable) - 6} more" if len(unstable) > 6 else ""
        notes.append(f"a perturbed vehicle's linear model is unstable for {where}{more}: "
                     "no elasticity there (left empty in the tables)")
    return notes


def _share(fraction: float | None) -> str:
    """A share in per cent, ``-`` for a share of no runs."""
    return "-" if fraction is None else f"{100 * fraction:.1f}%"


def study_table(run: StudyRun) -> str:
    """A study's summary: vehicles and chunks, per speed the ok share and the gain's spread
    over the vehicles that have a gain, and each check's outcome."""
    summary = run.summary
    lines = [f"{run.spec.name}: {summary.vehicles} vehicles ({run.spec.method}), {run.chunks} "
             "chunks" + (f", {run.found} found finished" if run.found else ""),
             f"{'speed':>7}  {'ok':>6}  {'K_dtheta: min':>13} {'median':>8} {'max':>8}"]
    for s in summary.speeds:
        # an unstable vehicle has no gain: left out of min/median/max, and counted
        left = s.counts.get("unstable", 0)
        note = f"  ({left} unstable left out)" if left else ""
        if s.K_dtheta is not None:
            lo, _, median, _, hi = s.K_dtheta
            lines.append(f"{ms_to_kmh(s.speed):>7g}  {100 * s.ok_fraction:>5.1f}%  "
                         f"{lo:>13.4f} {median:>8.4f} {hi:>8.4f}{note}")
        else:
            lines.append(f"{ms_to_kmh(s.speed):>7g}  {100 * s.ok_fraction:>5.1f}%  "
                         f"{'-':>13} {'-':>8} {'-':>8}{note}")
    for c in summary.checks:
        ay = f"{c.peak_ay_median:.2f}" if c.peak_ay_median is not None else "-"
        lines.append(f"check {c.label}: {_share(c.lifted_fraction)} lift a wheel, "
                     f"{_share(c.rolled_fraction)} roll over, peak ay {ay} m/s^2 "
                     "(median)" + (f"; {c.failed} runs failed" if c.failed else "")
                     + (f" ({c.timed_out} at the wall-clock limit)" if c.timed_out else "")
                     + (f"; {c.not_run} not run (the vehicle's own schedule has no table)"
                        if c.not_run else ""))
    return "\n".join(lines)
