"""Regenerate docs/paper-reproduction.md and docs/figures/figure32.png: the paper's published
results beside the tool's, row by row.

Run from the repository root:  python docs/scripts/paper_reproduction.py

The tool's values come from the paper preset ``configs/clever-paper.yaml`` (eq 6 kinematic
steer demand, the paper's DTC); the engineering default ``configs/clever.yaml`` is shown beside
it where it differs. ``tests/test_paper_reproduction.py`` recomputes every row the report marks
"agree" and checks it against the row's stated bounds.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tiltgain import Override, compare_models, load_config, load_manoeuvre, manoeuvre_metrics, sweep
from tiltgain.design.sweep import DTC_LAW, dtc_response, frequency_grid
from tiltgain.linear.controller import controller_gains
from tiltgain.linear.response import vehicle_response
from tiltgain.linear.tilt_actuator import tilt_time_constant
from tiltgain.nonlinear.runs import ControllerSetting, run_manoeuvre
from tiltgain.nonlinear.vehicle import NonlinearVehicle

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "configs" / "clever-paper.yaml"
DEFAULT = ROOT / "configs" / "clever.yaml"
MANOEUVRES = ROOT / "configs" / "manoeuvres"
REPORT = ROOT / "docs" / "paper-reproduction.md"
FIGURE = ROOT / "docs" / "figures" / "figure32.png"
COMMAND = "python docs/scripts/paper_reproduction.py"
V30 = 30 / 3.6

BRINK_LOAD = 65.0
"""Inner-wheel load [N] that counts as "the brink of roll-over (i.e. zero inner wheel load)"
for DTC on the figure of eight: 5% of the static rear-wheel load (1301 N)."""

FIG32_READ_OFF = ((0, 0.45), (10, 0.45), (20, 0.43), (30, 0.40), (40, 0.33), (50, 0.25),
                  (60, 0.18), (70, 0.12), (80, 0.09), (90, 0.07), (100, 0.06), (110, 0.05),
                  (120, 0.05))
"""Figure 32 as far as the text fixes it, NOT digitised from the figure (our copy of the paper
is text only): Kδθ = 0.4 at 30 km/h (sections 6-7), the axis 0.05-0.45, "falling with
speed" and "horizontal asymptotes at each end of the speed range". Between those anchors the
curve is a smooth guess, drawn dashed and labelled approximate."""


@dataclass(frozen=True)
class Row:
    """One published result beside the tool's.

    ``value`` is the tool's number that is checked; the row agrees when ``lo <= value <= hi``
    (the stated tolerance). ``cause`` explains a difference.
    """

    key: str
    what: str
    paper: str
    source: str
    tool: str
    value: float
    lo: float
    hi: float
    cause: str = ""

    @property
    def agree(self) -> bool:
        return bool(self.lo <= self.value <= self.hi)


# --------------------------------------------------------------------------------------------
# Computation


def _z(x: float, digits: int = 2) -> float:
    """``x``, or 0 when it rounds to zero at ``digits`` (no "-0.00" in the report)."""
    return 0.0 if round(x, digits) == 0 else x


def _db(x) -> np.ndarray:
    return 20.0 * np.log10(np.abs(x))


def linear_results(cfg) -> dict:
    """Figures 20-23 at 30 km/h from the linear model (DTC and SDTC 0.2/0.3/0.4)."""
    s = cfg.sweep
    plot_f = frequency_grid(s.plot_band, s.points_per_decade)      # the figures' 0.01-10 Hz
    dtc = dtc_response(cfg, V30, plot_f)
    sdtc = vehicle_response(cfg.vehicle, V30, plot_f)
    principal = (plot_f >= 0.1) & (plot_f <= 2.0)
    out = {"ay_dc_db": float(_db(dtc.ay_steady)), "dfz_dc_db": float(_db(dtc.dfz_steady))}
    for name, resp, gains in (("dtc", dtc, (0.0,)), ("sdtc", sdtc, (0.2, 0.3, 0.4))):
        for k in gains:
            ay, dfz = _db(resp.ay(k)), _db(resp.dfz(k))
            i, j = int(np.argmax(ay)), int(np.argmax(dfz))
            tag = name if name == "dtc" else f"k{k:g}"
            out[f"{tag}_ay_peak_db"] = float(ay[i])
            out[f"{tag}_ay_peak_hz"] = float(plot_f[i])
            out[f"{tag}_ay_rise_db"] = float(ay[i] - _db(resp.ay_steady))
            out[f"{tag}_dfz_peak_db"] = float(dfz[j])
            out[f"{tag}_dfz_peak_hz"] = float(plot_f[j])
            out[f"{tag}_dfz_principal_max"] = float(np.max(np.abs(resp.dfz(k))[principal]))
    return out


def _runs(cfg, man, gains):
    """One run per gain; Kδθ = 0 is always the paper's DTC (kinematic law, δf = Rw·δw)."""
    settings = [ControllerSetting(f"K_dtheta = {k:g}",
                                  controller_gains(cfg.vehicle, V30, k,
                                                   DTC_LAW if k == 0 else None))
                for k in gains]
    runs = run_manoeuvre(cfg, man, V30, settings)
    return runs, [manoeuvre_metrics(r, man) for r in runs]


def _steady_dfz(run, windows) -> float:
    """Largest |mean ΔFz| over the given (start, end) windows [N]: the steady cornering value."""
    return max(abs(float(np.mean(run.dF_z[(run.t > a) & (run.t <= b)]))) for a, b in windows)


def _tilt_rise_time(run, start: float) -> float:
    """Time from ``start`` until the tilt first reaches 90% of its final value [s]."""
    final = float(np.mean(run.theta[run.t >= run.t[-1] - 0.25]))
    reached = np.flatnonzero((run.t >= start) & (run.theta >= 0.9 * final))
    return float(run.t[reached[0]] - start) if reached.size else math.inf


def figure_of_eight(cfg) -> dict:
    """Figures 24-25 and the ≈15 %: the figure of eight scaled (bisection) so that DTC's inner
    wheel load falls to BRINK_LOAD, then DTC and SDTC 0.2/0.4 on it."""
    man0 = load_manoeuvre(MANOEUVRES / "figure-of-eight.yaml")
    lo, hi = 0.3, 3.0
    for _ in range(16):
        mid = 0.5 * (lo + hi)
        if _runs(cfg, man0.scaled(mid), (0.0,))[1][0].min_inner_wheel_load > BRINK_LOAD:
            lo = mid
        else:
            hi = mid
    man = man0.scaled(lo)
    runs, metrics = _runs(cfg, man, (0.0, 0.2, 0.4))
    windows = ((3.25, 3.5), (6.75, 7.0))     # the last 0.25 s of each held corner
    out = {"scale": lo, "amplitude": 3.5 * lo}
    for run, m in zip(runs, metrics, strict=True):
        tag = f"k{m.K_dtheta:g}"
        steady = _steady_dfz(run, windows)
        out[f"{tag}_peak_ay"] = m.peak_ay
        out[f"{tag}_min_inner"] = m.min_inner_wheel_load
        out[f"{tag}_peak_dfz"] = m.peak_dfz
        out[f"{tag}_excess"] = m.peak_dfz - steady
        out[f"{tag}_energy"] = m.actuator_energy_kj
        out[f"{tag}_supply"] = m.supply_energy_kj
    out["peak_ratio"] = out["k0.4_peak_dfz"] / out["k0_peak_dfz"]
    out["excess_ratio"] = out["k0.4_excess"] / out["k0_excess"]
    out["peak_ratio_02"] = out["k0.2_peak_dfz"] / out["k0_peak_dfz"]
    out["excess_ratio_02"] = out["k0.2_excess"] / out["k0_excess"]
    return out


def steps(cfg) -> dict:
    """Figures 26-29 (step-ayd) and 30-31 (severe-step)."""
    out = {}
    man = load_manoeuvre(MANOEUVRES / "step-ayd.yaml")
    runs, metrics = _runs(cfg, man, (0.0, 0.2, 0.3, 0.4))
    for run, m in zip(runs, metrics, strict=True):
        tag = f"k{m.K_dtheta:g}"
        out[f"step_{tag}_min_steer_deg"] = math.degrees(float(np.min(run.delta_f)))
        out[f"step_{tag}_overshoot"] = m.ay_overshoot_pct if m.ay_overshoot_pct is not None \
            else math.nan
        out[f"step_{tag}_peak_ay"] = m.peak_ay
        out[f"step_{tag}_min_inner"] = m.min_inner_wheel_load
        out[f"step_{tag}_peak_dfz"] = m.peak_dfz
        out[f"step_{tag}_tilt_rise"] = _tilt_rise_time(run, 0.5)
        out[f"step_{tag}_energy"] = m.actuator_energy_kj
    man = load_manoeuvre(MANOEUVRES / "severe-step.yaml")
    runs, metrics = _runs(cfg, man, (0.0, 0.4))
    for run, m in zip(runs, metrics, strict=True):
        tag = f"k{m.K_dtheta:g}"
        out[f"severe_{tag}_rolled"] = float(m.rolled_over)
        out[f"severe_{tag}_roll_time"] = m.roll_over_time_s or math.nan
        out[f"severe_{tag}_peak_ay"] = m.peak_ay
        out[f"severe_{tag}_min_inner"] = m.min_inner_wheel_load
        out[f"severe_{tag}_lift_time"] = m.lift_time_s
        out[f"severe_{tag}_max_steer_deg"] = math.degrees(float(np.max(run.delta_f)))
        out[f"severe_{tag}_min_steer_deg"] = math.degrees(float(np.min(run.delta_f)))
        out[f"severe_{tag}_max_tilt_deg"] = math.degrees(float(np.max(run.theta)))
        out[f"severe_{tag}_energy"] = m.actuator_energy_kj
    return out


def tilt_loop(cfg) -> dict:
    """Figure 12 and figures 14-19: the three chirps, the τ fit at ±10° and ±1°, unloaded."""

    out = {"tau_eq57": tilt_time_constant(cfg.vehicle.hydraulics)}
    full = compare_models(cfg, V30)
    small = compare_models(cfg, V30, tilt_amplitude=math.radians(1.0))
    unloaded_cfg = load_config(PAPER, [Override("nonlinear.actuator_load", "none", "script")])
    unloaded = compare_models(unloaded_cfg, V30)
    for tag, c in (("", full), ("small_", small), ("unloaded_", unloaded)):
        out[f"{tag}tau_best"] = c.tilt_fit.tau_best
        out[f"{tag}nrms_best"] = c.tilt_fit.nrms_best
        for case in c.cases:
            for k, v in case.nrms.items():
                out[f"{tag}{case.name}_{k}"] = v
    return out


def compute() -> dict:
    """Everything the report needs."""
    # Figure 32 is the optimiser's gain at every speed: rows that miss the criterion keep the
    # least-rise gain here instead of the tables' default policy of holding a neighbour's.
    least = [Override("sweep.infeasible", "least-rise", "script")]
    paper, default = load_config(PAPER, least), load_config(DEFAULT, least)
    sched = sweep(paper)
    sched_default = sweep(default)

    short = load_config(PAPER, [*least, Override("lateral.sigma_r", "0.3 m", "script")])
    variant = {"sigma_r03_dtc_ay_peak_db": linear_results(short)["dtc_ay_peak_db"],
               "sigma_r03_k30": next(r.K_dtheta for r in sweep(short).rows
                                     if r.speed_kmh == 30)}
    res = {"variant": variant, "linear": linear_results(paper), "eight": figure_of_eight(paper),
           "steps": steps(paper), "tilt": tilt_loop(paper),
           "schedule": [(r.speed_kmh, r.K_dtheta, r.status, r.ay_steady_state)
                        for r in sched.rows],
           "schedule_default": [(r.speed_kmh, r.K_dtheta, r.status) for r in sched_default.rows],
           "static_rear": NonlinearVehicle(paper.vehicle, V30).rear_load}
    res["eight_default"] = figure_of_eight(default)
    return res


# --------------------------------------------------------------------------------------------
# The rows


def _k(res, kmh, which="schedule"):
    return next(r for r in res[which] if r[0] == kmh)


def rows(res) -> list[Row]:
    lin, e8, st, tl = res["linear"], res["eight"], res["steps"], res["tilt"]
    e8d = res["eight_default"]
    k30, k30d = _k(res, 30), _k(res, 30, "schedule_default")
    k10, k20, k120 = _k(res, 10), _k(res, 20), _k(res, 120)
    sched = res["schedule"]
    falling = all(b[1] < a[1] for a, b in zip(sched[2:], sched[3:], strict=False))
    neg = [r[0] for r in sched if r[3] <= 0]
    out = [
        Row("k30", "Kδθ at 30 km/h", "0.4", "text, sections 6-7",
            f"{k30[1]:.3f} ({k30[2]}); default file {k30d[1]:.3f}", k30[1], 0.35, 0.45),
        Row("f20_dc", "DTC |ay/ayd| at DC (fig 20)",
            "below 0 dB (\"under-steer effect introduced by the kinematic rear-wheel steer\")",
            "text; axis −4..4 dB", f"{lin['ay_dc_db']:.2f} dB", lin["ay_dc_db"], -4.0, 0.0),
        Row("f20_peak", "DTC |ay/ayd| peak level (fig 20)",
            "above 0 dB (\"exceed the demand lateral acceleration\"), inside the −4..4 dB axis",
            "text; figure axis", f"{lin['dtc_ay_peak_db']:+.2f} dB "
            f"({lin['dtc_ay_rise_db']:.2f} dB above its DC)", lin["dtc_ay_peak_db"], 0.0, 4.0,
            "just above the axis top: the resonance is set by the assumed relaxation lengths "
            "and τ, none of them in the paper; σr = 0.3 m instead of 0.4 m gives "
            f"{res['variant']['sigma_r03_dtc_ay_peak_db']:+.2f} dB with K(30) = "
            f"{res['variant']['sigma_r03_k30']:.3f}, but loses row c15_excess "
            "(docs/presets.md)"),
        Row("f20_freq", "DTC |ay/ayd| peak frequency (fig 20)", "between 1 and 2 Hz", "text",
            f"{lin['dtc_ay_peak_hz']:.2f} Hz", lin["dtc_ay_peak_hz"], 1.0, 2.0),
        Row("f21_peak", "DTC |ΔFz/ayd| peak level (fig 21)", "inside the 30..60 dB axis",
            "figure axis", f"{lin['dtc_dfz_peak_db']:.1f} dB re 1 N/(m/s²)",
            lin["dtc_dfz_peak_db"], 30.0, 60.0),
        Row("f21_freq", "DTC |ΔFz/ayd| peak frequency (fig 21)", "between 1 and 2 Hz", "text",
            f"{lin['dtc_dfz_peak_hz']:.2f} Hz", lin["dtc_dfz_peak_hz"], 1.0, 2.0),
        Row("f21_dc", "DTC |ΔFz/ayd| at DC (fig 21)", "inside the 30..60 dB axis", "figure axis",
            f"{lin['dfz_dc_db']:.1f} dB", lin["dfz_dc_db"], 30.0, 60.0),
    ]
    for k in (0.2, 0.3, 0.4):
        t = f"k{k:g}"
        out.append(Row(f"f22_{t}", f"SDTC Kδθ = {k:g}: peak |ay/ayd| (fig 22)",
                       "never above the demand, 0 dB (\"range was chosen so that ...\")",
                       "text", f"{lin[t + '_ay_peak_db']:+.2f} dB at "
                       f"{lin[t + '_ay_peak_hz']:.2f} Hz "
                       f"({_z(lin[t + '_ay_rise_db']):.2f} dB above its DC)",
                       lin[t + "_ay_peak_db"], -20.0, 0.0,
                       "our DTC's resonance is higher than the paper's (row f20_peak), so the "
                       "smallest of the paper's gains still lets |ay/ayd| cross 0 dB"))
    out += [
        Row("f22_flat", "SDTC Kδθ = 0.4: rise of |ay/ayd| above DC (fig 22)",
            "none: \"constant across the frequency range ... with a steering gain of 0.4\"",
            "text", f"{_z(lin['k0.4_ay_rise_db'], 3):.3f} dB", lin["k0.4_ay_rise_db"], -0.1, 0.1),
        Row("f22_order", "rise above DC falls with the gain (fig 22)",
            "DTC highest, 0.4 flat", "figure, as described",
            " > ".join(f"{_z(lin[t + '_ay_rise_db']):.2f}"
                       for t in ("dtc", "k0.2", "k0.3", "k0.4")) + " dB",
            float(lin["dtc_ay_rise_db"] > lin["k0.2_ay_rise_db"] > lin["k0.3_ay_rise_db"]
                  > lin["k0.4_ay_rise_db"]), 1.0, 1.0),
    ]
    for k in (0.2, 0.3, 0.4):
        t = f"k{k:g}"
        ratio = lin[t + "_dfz_principal_max"] / lin["dtc_dfz_principal_max"]
        out.append(Row(f"f23_{t}", f"SDTC Kδθ = {k:g}: peak |ΔFz/ayd| over 0.1-2 Hz / DTC's "
                       "(fig 23)", "below 1 (\"load transfer is also reduced over ... 0.1 - 2Hz\")",
                       "text", f"{ratio:.3f} (peak {lin[t + '_dfz_peak_db']:.1f} dB at "
                       f"{lin[t + '_dfz_peak_hz']:.2f} Hz)", ratio, 0.0, 0.999))
    out += [
        Row("f32_low", "figure 32, low-speed end (10-20 km/h)",
            "≈0.45, a horizontal asymptote", "read off (approximate: axis top, text)",
            f"10 km/h {k10[1]:.3f} ({k10[2]}), 20 km/h {k20[1]:.3f} ({k20[2]})", k10[1],
            0.40, 0.50, "no gain meets the no-rise criterion at 10-20 km/h: the b·ṙ zero at V/b "
            "and the slow tyre-lag mode make |ay/ayd| rise whatever Kδθ is; the plateau is a "
            "choice the paper does not state (docs/model.md, \"The low-speed end\")"),
        Row("f32_high", "figure 32, high-speed end (120 km/h)", "≈0.05, a horizontal asymptote",
            "read off (approximate: axis bottom, text)",
            f"{k120[1]:.3f} ({k120[2]}); still falling", k120[1], 0.04, 0.07,
            f"under eq 6 the steady ay/ayd is ≤ 0 from {min(neg):g} km/h (the kinematic rear "
            "steer and camber outweigh L/V²), so no gain meets the criterion there and the "
            "gain keeps "
            "falling; Kθ ≈ 0.7 puts 120 km/h at 0.049 but loses figure 26's counter-steer "
            "(docs/model.md, \"The high-speed end\")" if neg else ""),
        Row("f32_shape", "figure 32, shape from 30 km/h up", "falling with speed",
            "text", "falling at every step" if falling else "not monotonic", float(falling),
            1.0, 1.0),
        Row("f24_brink", "figure of eight: DTC at the brink of lift-off (figs 24-25)",
            "\"would almost lead to the vehicle rolling over\"", "text",
            f"demand ±{e8['amplitude']:.2f} m/s² (bisection) gives min inner load "
            f"{e8['k0_min_inner']:.0f} N", e8["k0_min_inner"], 0.0, 2 * BRINK_LOAD),
        Row("f24_peak", "figure of eight: peak |ay| of DTC (fig 24)", "within the −4..3 m/s² axis",
            "figure axis", f"DTC {e8['k0_peak_ay']:.2f}, 0.2 {e8['k0.2_peak_ay']:.2f}, "
            f"0.4 {e8['k0.4_peak_ay']:.2f} m/s²", e8["k0_peak_ay"], 0.0, 4.0,
            "to reach the brink our DTC needs a ±3.9 m/s² demand and overshoots to 4.9 m/s²: "
            "our DTC is less stable than the paper's (assumed σ, τ; the paper's manoeuvre is "
            "not given)"),
        Row("f25_safe", "figure of eight: SDTC 0.4 keeps the inner wheel loaded (fig 25)",
            "\"the inner wheel load is still in a safe range\"", "text",
            f"0.2: {e8['k0.2_min_inner']:.0f} N, 0.4: {e8['k0.4_min_inner']:.0f} N "
            f"(static {res['static_rear']:.0f} N)", e8["k0.4_min_inner"],
            0.3 * res["static_rear"], math.inf),
        Row("c15_peak", "≈15 %: peak |ΔFz| SDTC 0.4 / DTC, figure of eight at the brink",
            "≈0.15 (conclusions: \"approximately 15% of the original value\")", "text",
            f"{e8['peak_ratio']:.2f} (0.2: {e8['peak_ratio_02']:.2f}); default file "
            f"{e8d['peak_ratio']:.2f}", e8["peak_ratio"], 0.10, 0.20,
            "the steady cornering part of ΔFz is the same for every gain, so a peak ratio of "
            "0.15 needs a steady part below 15 % of DTC's peak; ours is "
            f"{100 * (e8['k0.4_peak_dfz'] - e8['k0.4_excess']) / e8['k0_peak_dfz']:.0f} %"),
        Row("c15_excess", "≈15 %: transient excess (peak − steady) SDTC 0.4 / DTC, same runs",
            "≈0.15", "text (our reading of the metric)",
            f"{e8['excess_ratio']:.3f} (0.2: {e8['excess_ratio_02']:.2f}); default file "
            f"{e8d['excess_ratio']:.3f}", e8["excess_ratio"], 0.10, 0.20,
            "closest reading of the 15 %; the rest is the DTC overshoot of our model (row "
            "f24_peak) and the unknown manoeuvre"),
        Row("f26_counter", "step in ayd: counter-steer at Kδθ = 0.4 (fig 26)",
            "some counter-steer, brief, within the −4° axis", "text; figure axis",
            f"min δf: 0.2 {st['step_k0.2_min_steer_deg']:.2f}°, 0.3 "
            f"{st['step_k0.3_min_steer_deg']:.2f}°, 0.4 {st['step_k0.4_min_steer_deg']:.2f}°",
            st["step_k0.4_min_steer_deg"], -4.0, -0.1),
        Row("f27_overshoot", "step in ayd: ay overshoot falls with the gain (fig 27)",
            "\"reducing over-shoot in the lateral acceleration\"", "text",
            f"0.2 {st['step_k0.2_overshoot']:.0f} %, 0.3 {st['step_k0.3_overshoot']:.0f} %, "
            f"0.4 {st['step_k0.4_overshoot']:.0f} %",
            float(st["step_k0.2_overshoot"] > st["step_k0.3_overshoot"]
                  > st["step_k0.4_overshoot"]), 1.0, 1.0),
        Row("f27_peak", "step in ayd: peak ay (fig 27)", "within the −2..5 m/s² axis",
            "figure axis", f"0.2 {st['step_k0.2_peak_ay']:.2f}, 0.4 {st['step_k0.4_peak_ay']:.2f}"
            " m/s²", st["step_k0.2_peak_ay"], 0.0, 5.0),
        Row("f28_dfz", "step in ayd: load transfer falls with the gain (fig 28)",
            "\"an even smaller load transfer\"", "text",
            f"peak |ΔFz| 0.2 {st['step_k0.2_peak_dfz']:.0f}, 0.3 {st['step_k0.3_peak_dfz']:.0f}, "
            f"0.4 {st['step_k0.4_peak_dfz']:.0f} N",
            float(st["step_k0.2_peak_dfz"] > st["step_k0.3_peak_dfz"]
                  > st["step_k0.4_peak_dfz"]), 1.0, 1.0),
        Row("f28_min", "step in ayd: smallest rear wheel load (fig 28)",
            "≥ 600 N (the axis bottom)", "read off (axis)",
            f"0.2 {st['step_k0.2_min_inner']:.0f}, 0.4 {st['step_k0.4_min_inner']:.0f} N",
            st["step_k0.2_min_inner"], 600.0, math.inf,
            "our 4 m/s² step (an assumption of step-ayd.yaml: the paper gives the step's "
            "energy, 1.3 kJ, not its size) is harsher than the paper's"),
        Row("f29_tilt", "step in ayd: tilt faster with the gain (fig 29)",
            "\"a faster response in the tilt angle\"", "text",
            f"90 % tilt after 0.2 {st['step_k0.2_tilt_rise']:.2f} s, 0.3 "
            f"{st['step_k0.3_tilt_rise']:.2f} s, 0.4 {st['step_k0.4_tilt_rise']:.2f} s",
            float(st["step_k0.2_tilt_rise"] >= st["step_k0.3_tilt_rise"]
                  >= st["step_k0.4_tilt_rise"]), 1.0, 1.0,
            "the tilt loop itself does not see the steering; only the lower actuator load "
            "under SDTC speeds it up"),
        Row("f30_survive", "severe step, Kδθ = 0.4: no roll-over (figs 30-31)",
            "survives (\"extended stability\")", "text",
            "survives" if not st["severe_k0.4_rolled"] else
            f"rolls over at {st['severe_k0.4_roll_time']:.2f} s",
            1.0 - st["severe_k0.4_rolled"], 1.0, 1.0),
        Row("f30_dtc", "severe step, DTC", "\"may have lead to the vehicle rolling over\"",
            "text", f"rolls over at {st['severe_k0_roll_time']:.2f} s"
            if st["severe_k0_rolled"] else "survives", st["severe_k0_rolled"], 1.0, 1.0),
        Row("f31_inner", "severe step, Kδθ = 0.4: smallest inner wheel load (fig 31)",
            "\"almost reaches zero\"", "text",
            f"{st['severe_k0.4_min_inner']:.0f} N, lifted for "
            f"{st['severe_k0.4_lift_time']:.2f} s", st["severe_k0.4_min_inner"], 0.0,
            0.15 * res["static_rear"]),
        Row("f30_ay", "severe step, Kδθ = 0.4: peak ay (fig 30)", "around 8 m/s²", "text",
            f"{st['severe_k0.4_peak_ay']:.2f} m/s²", st["severe_k0.4_peak_ay"], 7.0, 9.0,
            "our demand is 8 m/s² (severe-step.yaml); the kinematic law reaches only 69 % of "
            "the demand at 30 km/h in steady state, the paper's demand is not given"),
        Row("f30_steer", "severe step, Kδθ = 0.4: largest δf (fig 30)",
            "within the 18° axis", "figure axis",
            f"{st['severe_k0.4_max_steer_deg']:.1f}° (min {st['severe_k0.4_min_steer_deg']:.2f}°)",
            st["severe_k0.4_max_steer_deg"], 0.0, 18.0),
        Row("f31_tilt", "severe step, Kδθ = 0.4: largest tilt (fig 31)", "within the 50° axis",
            "figure axis", f"{st['severe_k0.4_max_tilt_deg']:.1f}°",
            st["severe_k0.4_max_tilt_deg"], 0.0, 50.0),
        Row("energy", "actuator energy: figure of eight / step / severe",
            "≈1.2 / 1.3 / 2.3 kJ", "text",
            f"work into the cabin {e8['k0_energy']:.2f} / {st['step_k0.4_energy']:.2f} / "
            f"{st['severe_k0.4_energy']:.2f} kJ; supply {e8['k0_supply']:.2f} kJ (figure of "
            "eight)", e8["k0_energy"], 1.0, 1.4,
            "the paper does not say how it counts the energy; neither our work into the cabin "
            "nor the energy drawn from the supply matches all three"),
        Row("f12_tau", "figure 12: first-order fit of the non-linear tilt, small signal (±1°)",
            "a good fit with the design's τ", "text",
            f"best τ {tl['small_tau_best']:.3f} s vs eq 57 {tl['tau_eq57']:.3f} s "
            f"({100 * (tl['small_tau_best'] / tl['tau_eq57'] - 1):+.1f} %)",
            tl["small_tau_best"] / tl["tau_eq57"], 0.95, 1.05),
        Row("f12_tau10", "figure 12 at the paper's ±10°", "a good fit with the design's τ",
            "text", f"best τ {tl['tau_best']:.3f} s "
            f"({100 * (tl['tau_best'] / tl['tau_eq57'] - 1):+.1f} %), NRMS of that fit "
            f"{tl['nrms_best']:.3f}; unloaded actuator {tl['unloaded_tau_best']:.3f} s",
            tl["tau_best"] / tl["tau_eq57"], 0.95, 1.05,
            "at ±10° the cabin's gravity moment loads the actuator: through the valve's "
            "pressure gain Kc and the orifice it slows the loop, and the cabin on its oil "
            "column (5.0 Hz) is not a first-order lag (docs/tilt-loop.md)"),
        Row("f14", "steer chirp ±45°: ay and ΔFz, linear vs non-linear (figs 14-15)",
            "\"very close\"", "text", f"NRMS ay {tl['steer_a_y']:.3f}, ΔFz {tl['steer_dF_z']:.3f}",
            max(tl["steer_a_y"], tl["steer_dF_z"]), 0.0, 0.2),
        Row("f16", "tilt chirp ±10°: ay, linear vs non-linear (fig 16)", "\"a good match\"",
            "text", f"NRMS ay {tl['tilt_a_y']:.3f}, ΔFz {tl['tilt_dF_z']:.3f}, tilt "
            f"{tl['tilt_theta']:.3f}; unloaded actuator {tl['unloaded_tilt_a_y']:.3f}, "
            f"{tl['unloaded_tilt_dF_z']:.3f}, {tl['unloaded_tilt_theta']:.3f}", tl["tilt_a_y"],
            0.0, 0.3, "the load on the actuator (docs/tilt-loop.md): with the linear model's "
            "unloaded actuator the error falls to the figures after \"unloaded\""),
        Row("f18", "combined chirp: ay and ΔFz (figs 18-19)", "\"a reasonable match\"", "text",
            f"NRMS ay {tl['combined_a_y']:.3f}, ΔFz {tl['combined_dF_z']:.3f}",
            max(tl["combined_a_y"], tl["combined_dF_z"]), 0.0, 0.4),
    ]
    return out


# --------------------------------------------------------------------------------------------
# Output


def figure32(res, path: Path) -> None:
    """Figure 32: the tool's schedules with the paper's curve (approximate) overlaid."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.12, top=0.9)
    px, py = zip(*FIG32_READ_OFF, strict=True)
    ax.plot(px, py, "k--", lw=1.5, label="paper, figure 32 (approximate, from the text)")
    for key, style, label in (("schedule", "C0", "paper preset (kinematic law, eq 6)"),
                              ("schedule_default", "C1", "default (compensated law)")):
        sp = np.array([r[0] for r in res[key]])
        k = np.array([r[1] for r in res[key]])
        ok = np.array([r[2] == "ok" for r in res[key]])
        ax.plot(sp, k, "-", color=style, lw=1.2, label=label)
        ax.plot(sp[ok], k[ok], "o", color=style)
        ax.plot(sp[~ok], k[~ok], "o", mfc="white", color=style)
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("Kδθ [rad/rad]")
    ax.set_ylim(0.0, 1.05)
    ax.set_xlim(0, 120)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Figure 32: steering gain against speed (open circles: infeasible rows)",
                 fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", metadata={"Software": None})


def markdown(res, table: list[Row]) -> str:
    lin, e8 = res["linear"], res["eight"]
    n_agree = sum(r.agree for r in table)
    lines = [
        "# Reproducing the paper",
        "",
        f"Generated by `{COMMAND}`; do not edit by hand. The tool's values come from the "
        "paper preset `configs/clever-paper.yaml` (eq 6 kinematic steer demand, the paper's "
        "DTC δf = Rw·δw with Kδθ = 0; `docs/presets.md`), at 30 km/h unless stated. "
        "`tests/test_paper_reproduction.py` recomputes every row marked *agree* and checks it "
        "against its bounds, so a regression fails CI.",
        "",
        "Our copy of the paper is text only: its figures are not available to read values off. "
        "Where the text gives no number, the *paper* column gives what the text says about the "
        "figure and the figure's axis range (which MATLAB chose to contain the curves); "
        "figure 32's curve is drawn from the text's constraints only (approximate).",
        "",
        f"{n_agree} of {len(table)} rows agree.",
        "",
        "| key | result | paper | source | tool | bounds for *agree* | verdict | cause of a "
        "difference |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def bound(x: float) -> str:
        return "∞" if x == math.inf else f"{x:.4g}"

    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    for r in table:
        b = "true" if r.lo == r.hi == 1.0 else f"[{bound(r.lo)}, {bound(r.hi)}]"
        verdict = "agree" if r.agree else "**differ**"
        width = r.hi - r.lo
        if r.agree and math.isfinite(width) and width > 0 and any(
                abs(r.value - x) < 0.05 * width and not r.value == x == 0.0
                for x in (r.lo, r.hi)):
            verdict = "agree (edge)"
        lines.append(" | ".join(["", r.key, cell(r.what), cell(r.paper), cell(r.source),
                                 cell(r.tool), b, verdict,
                                 "" if r.agree else cell(r.cause), ""]).strip())
    lines += [
        "",
        "Boolean rows (bounds *true*) check an ordering or an event; their tool value is 1 when "
        "it holds. *agree (edge)*: inside the bounds but within 5 % of their width from one of "
        "them, a weak agreement.",
        "",
        "## How the time-domain rows were run",
        "",
        "Non-linear model, 30 km/h, the preset's steer demand law, fixed gains (0, 0.2, 0.3, "
        "0.4 as in the figures). Figure of eight (figures 24-25, the only runs the paper "
        "shows with DTC): `configs/manoeuvres/figure-of-eight.yaml` scaled by bisection until "
        f"DTC's smallest inner-wheel load is {BRINK_LOAD:g} N (5 % of the static "
        f"{res['static_rear']:.0f} N), the paper's \"brink of roll-over\": scale "
        f"{e8['scale']:.4f}, i.e. ±{e8['amplitude']:.3f} m/s². The ≈15 % is checked two ways on "
        "these runs: the peak |ΔFz| ratio, and the transient excess, peak |ΔFz| minus the "
        "steady cornering value (mean |ΔFz| over the last 0.25 s of each held corner). "
        "Figures 26-29: `step-ayd.yaml` (ideal 4 m/s² step). Figures 30-31: `severe-step.yaml` "
        "(8 m/s², 0.2 s rise). Figure 12 and 14-19: `tiltgain compare-models`' three chirps.",
        "",
        "## Figure 32",
        "",
        "![figure 32](figures/figure32.png)",
        "",
        "The paper preset's schedule: " + ", ".join(
            f"{s:g} km/h {k:.3f}{'' if st == 'ok' else '*'}" for s, k, st, _ in res["schedule"])
        + " (* infeasible). The default file's: " + ", ".join(
            f"{s:g} km/h {k:.3f}{'' if st == 'ok' else '*'}"
            for s, k, st in res["schedule_default"]) + ".",
        "",
        "## Figures 20-23 in numbers",
        "",
        "| line | peak \\|ay/ayd\\| [dB] | at [Hz] | rise above DC [dB] | peak \\|ΔFz/ayd\\| [dB] "
        "| at [Hz] |",
        "|---|---|---|---|---|---|",
    ]
    for tag, name in (("dtc", "DTC (δf = Rw·δw, Kδθ = 0)"), ("k0.2", "SDTC 0.2"),
                      ("k0.3", "SDTC 0.3"), ("k0.4", "SDTC 0.4")):
        lines.append(f"| {name} | {lin[tag + '_ay_peak_db']:+.2f} | "
                     f"{lin[tag + '_ay_peak_hz']:.2f} | {_z(lin[tag + '_ay_rise_db']):.2f} | "
                     f"{lin[tag + '_dfz_peak_db']:.1f} | {lin[tag + '_dfz_peak_hz']:.2f} |")
    lines += ["", f"DC levels (all gains): |ay/ayd| {lin['ay_dc_db']:.2f} dB, |ΔFz/ayd| "
              f"{lin['dfz_dc_db']:.1f} dB re 1 N/(m/s²). Frequencies 0.01-10 Hz (the figures' "
              "axis), 100 points per decade.", ""]
    return "\n".join(lines)


def main() -> int:
    res = compute()
    table = rows(res)
    REPORT.write_text(markdown(res, table), encoding="utf-8")
    figure32(res, FIGURE)
    for r in table:
        print(f"{r.key:<12} {'agree ' if r.agree else 'DIFFER'} {r.tool}")
    print(f"wrote {REPORT.relative_to(ROOT)} and {FIGURE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
