"""Regenerate docs/paper-reproduction.md and docs/figures/figure32.png: the paper's published
results beside the tool's, row by row.

Run from the repository root:  python docs/scripts/paper_reproduction.py

The tool's values come from the paper preset ``configs/clever-paper.yaml`` (eq 6 kinematic
steer demand, the paper's DTC); the engineering default ``configs/clever.yaml`` is shown beside
it where it differs. ``tests/test_paper_reproduction.py`` recomputes every row the report marks
"agree" and checks it against the row's stated bounds.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tiltgain import Override, compare_models, load_config, load_manoeuvre, manoeuvre_metrics, sweep
from tiltgain.design.sweep import DTC_LAW, dtc_response, frequency_grid
from tiltgain.linear.cabin_moment import tilt_geometry
from tiltgain.linear.closed_loop import vehicle_response
from tiltgain.linear.controller import controller_gains
from tiltgain.linear.param_set import ParamSet
from tiltgain.linear.rational import Rational, RationalRow, coefficients
from tiltgain.linear.response import demand, open_loop
from tiltgain.linear.suspension import bearing_reaction_mass, rear_cog_above_bearing
from tiltgain.linear.tilt_actuator import coupled_servo, tilt_time_constant
from tiltgain.linear.vehicle_system import model_blocks
from tiltgain.nonlinear.runs import ControllerSetting, run_manoeuvre
from tiltgain.nonlinear.vehicle import NonlinearVehicle

sys.path.insert(0, str(Path(__file__).resolve().parent))
import calibrate_preset  # noqa: E402  (docs/scripts/calibrate_preset.py: the constraints it fits)

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "configs" / "clever-paper.yaml"
DEFAULT = ROOT / "configs" / "clever.yaml"
MANOEUVRES = ROOT / "configs" / "manoeuvres"
REPORT = ROOT / "docs" / "paper-reproduction.md"
FIGURE = ROOT / "docs" / "figures" / "figure32.png"
COMMAND = "python docs/scripts/paper_reproduction.py"
V30 = 30 / 3.6
PAPER_L = 2.4
"""Wheelbase L of Table 1 [m] (eq 6's δd = L·ayd/V² of figure 26's demand line)."""

EVIDENCE = ("independent", "calibration target", "by construction")
"""What a row's agreement is worth: *independent* evidence (nothing was tuned to it), a
*calibration target* (one of the constraints ``docs/scripts/calibrate_preset.py`` fitted the
unpublished σf, τ to), or true *by construction* (it follows from how the row is set up or from
another row)."""

CALIBRATED = frozenset({c.key.removesuffix("_lo").removesuffix("_hi")
                        for c in calibrate_preset.CONSTRAINTS} | {"f21_peak"})
"""Row keys that are calibration targets: the calibration's constraint keys (a phase axis's two
ends are one row; its ``f21_max`` is the row ``f21_peak``)."""

G = 9.81
STEP_READING = {
    "steer_top_deg": 12.0, "steer_tick_deg": 2.0, "tilt_top_deg": 30.0, "tilt_tick_deg": 5.0,
}
"""Figures 26 and 29's axis tops and tick spacing (the ticks are in our text copy). MATLAB puts
the top at the first tick above the largest value plotted, so figure 26's demand line δd =
L·ayd/V² (eq 6) ends between 10° and 12°, and figure 29's tilt, settling at θd = Kθ·ayd/g
(Kθ = 1), between 25° and 30°."""


def step_from_axes(L: float, V: float) -> tuple[float, float, float]:
    """(low, high, chosen) step size ayd [m/s²] that figures 26 and 29's axes allow."""
    r = STEP_READING
    steer = [math.radians(r["steer_top_deg"] - r["steer_tick_deg"]) * V * V / L,
             math.radians(r["steer_top_deg"]) * V * V / L]
    tilt = [math.radians(r["tilt_top_deg"] - r["tilt_tick_deg"]) * G,
            math.radians(r["tilt_top_deg"]) * G]
    lo, hi = max(steer[0], tilt[0]), min(steer[1], tilt[1])
    return lo, hi, round(0.5 * (lo + hi), 1)


SEVERE_READING = {"tilt_top_deg": 50.0, "tilt_tick_deg": 7.5}
"""Figure 31's tilt axis (ticks −10, −2.5, ..., 50): the tilt of the severe step settles
between 42.5° and 50°, so ayd = g·θ lies in 7.28-8.56 m/s², with the text's "around 8 m/s²"."""

FIG_AXES = {"f14": ("a_y", "steer", 2.0, "m/s²"), "f15": ("dF_z", "steer", 800.0, "N"),
            "f16": ("a_y", "tilt", 1.0, "m/s²"), "f17": ("dF_z", "tilt", 800.0, "N"),
            "f18": ("a_y", "combined", 3.0, "m/s²"), "f19": ("dF_z", "combined", 1500.0, "N")}
"""Figures 14-19: output, chirp and the half-span of the symmetric axis."""

PAPER_KQ = 5.504e-4
"""Kq of section 3.4 ("5.504·10−4", Table 1 5.505e-4) [m³/s], from eq 39 at the averaged load
pressure."""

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
    m = calibrate_preset.linear_metrics(cfg, ParamSet.single(cfg.vehicle))
    out["cal"] = {k: float(v[0]) for k, v in m.items()}
    return out


READINGS = (
    ("tool", "as implemented: mc in eqs 30-32, Ic about the cabin CoG, hr in eq 34's "
             "(a/L)·m·h·ay", "eq 34 prints mc in the same gravity term eq 31 prints with mf; "
             "eq 21 takes moments about the cabin CoG; eq 20's rear side force acts at hr"),
    ("mf", "eqs 30-32 as printed, mf read as the front axle's mass b·m/L (so mf·L − b·m = 0)",
           "weak: Table 1 has no mf, and eq 34 prints mc for the same term"),
    ("Ic_axis", "Ic about the tilt axis, Ic + mc·(hc − hθ)² (parallel axes), in both models",
                "weak: Table 1 calls Ic the cabin roll inertia, and eq 21 takes moments about "
                "the cabin CoG"),
    ("hr_theta", "eq 34's (a/L)·m·h·ay with hrθ = hr − hθ instead of hr",
                 "weak: eq 34 prints hr there and hrθ elsewhere, as eq 20 (moments about the "
                 "rear CoG, the tyre forces at the ground) gives"),
)
"""The readings of eqs 30-35 the text allows for the load transfer, and what the text says for
each. Only ``tool`` is adopted; the others are evaluated for their effect only."""


def reading_blocks(v, speed: float, reading: str):
    """The model's blocks at ``speed`` with eqs 30-35 read as ``reading`` (:data:`READINGS`).

    ``mf`` and ``hr_theta`` replace one term of G3/G4 (eqs 31-32; under ``coupled`` also in
    the piston's load) or of G5 (eq 36's ay path); ``Ic_axis`` is a parameter reading (the
    vehicle passed in must already have the substituted Ic, see :func:`reading_config`).
    """
    b = model_blocks(v, speed)
    lat = v.lateral
    if reading == "mf":
        geo, bm = tilt_geometry(v), lat.b * lat.m
        k = bm * geo.y_fc * v.model.g / lat.L
        g3 = Rational(coefficients(v.suspension.I_c, 0.0, -k), coefficients(1.0))
        g4 = Rational(coefficients(bm * geo.z_c / lat.L), coefficients(1.0))
        if b.tilt_steer is not None:   # coupled: the piston carries this cabin moment too
            tilt, steer = coupled_servo(v, b.lateral, g3, g4)
            return dataclasses.replace(b, g3=g3, g4=g4, tilt=tilt, tilt_steer=steer)
        return dataclasses.replace(b, g3=g3, g4=g4)
    if reading == "hr_theta":
        rz, hrt = bearing_reaction_mass(v), rear_cog_above_bearing(v)
        am = lat.a / lat.L * lat.m
        ratio = (rz * hrt - am * hrt) / (rz * hrt - am * v.cabin.h_r)   # b_ay scales G5
        nums = np.array(b.suspension.nums, dtype=float)
        nums[..., 0, :] *= ratio
        return dataclasses.replace(b, suspension=RationalRow(nums, b.suspension.den))
    return b


@contextlib.contextmanager
def nonlinear_reading(reading: str):
    """The non-linear model with eqs 30-35 read as ``reading``, term for term as
    :func:`reading_blocks` reads the linear one (``tool`` and ``Ic_axis``: as it is).

    ``mf``: eq 31's gravity term b·m·yfc·g/L and eq 32's cabin arm (b·m/L)·zcθ in the cabin
    equation (G3 and G4 with mf·L − b·m = 0), eq 34's last term kept; ``hr_theta``: eq 34's
    (a/L)·m·ay arm hrθ instead of hr. Applied to every :class:`NonlinearVehicle` made inside
    the block (the script's runs only; the package is not changed).
    """
    if reading not in ("mf", "hr_theta"):
        yield
        return
    original = NonlinearVehicle.__init__

    def init(self, v, speed):
        original(self, v, speed)
        lat, geo = v.lateral, tilt_geometry(v)
        bm_l = lat.b * lat.m / lat.L
        if reading == "mf":
            self.k_gravity = bm_l * geo.y_fc * v.model.g
            self.arm_cabin = bm_l * geo.z_c_theta
        else:
            self.rear_arm = lat.a / lat.L * lat.m * rear_cog_above_bearing(v)

    NonlinearVehicle.__init__ = init
    try:
        yield
    finally:
        NonlinearVehicle.__init__ = original


def reading_step_wheels(cfg, reading: str) -> dict:
    """Figure 28's wheel loads under ``reading`` (:func:`nonlinear_reading`)."""
    with nonlinear_reading(reading):
        return step_wheels(reading_config(cfg, reading))


def reading_config(cfg, reading: str):
    """``cfg`` with the parameter substitution of ``reading`` (only ``Ic_axis`` has one)."""
    if reading != "Ic_axis":
        return cfg
    v = cfg.vehicle
    i_c = v.suspension.I_c + v.cabin.m_c * (v.cabin.h_c - v.cabin.h_theta) ** 2
    return load_config(PAPER, [Override("suspension.I_c", f"{i_c:.6g} kg*m^2", "script")])


def reading_effects(cfg) -> dict:
    """Per reading: figure 21's DTC peak |ΔFz/ayd| [dB] and the linear model's ΔFz amplitude
    in the steer and tilt chirps of figures 15 and 17 [N] (peak gain over 0.1-2 Hz times the
    input amplitude: ±45° at the steering wheel, ±10° of tilt demand)."""
    f = frequency_grid(cfg.sweep.plot_band, cfg.sweep.points_per_decade)
    chirp = (f >= 0.1) & (f <= 2.0)
    out = {}
    for reading, _, _ in READINGS:
        c = reading_config(cfg, reading)
        v = c.vehicle
        ol = open_loop(reading_blocks(v, V30, reading), f)
        kdd, ktd = demand(v, ol.blocks.speeds, "kinematic", ol.lateral_dc)
        with np.errstate(all="ignore"):
            cl = ol.closed_loop(kdd, ktd, with_gain=False)
        dfz = np.abs(cl.dfz_dtc)
        steer = np.abs(ol.load * ol.g1)[chirp].max() * v.controller.R_w * math.radians(45.0)
        tilt = np.abs(ol.load * ol.g2t + ol.tilt_load)[chirp].max() * math.radians(10.0)
        out[reading] = {"f21_db": float(20 * np.log10(dfz.max())), "f15_n": float(steer),
                        "f17_n": float(tilt)}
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
        out[f"{tag}_dpl_bar"] = float(np.mean(np.abs(run.dP_L))) / 1e5
    out["peak_ratio"] = out["k0.4_peak_dfz"] / out["k0_peak_dfz"]
    out["excess_ratio"] = out["k0.4_excess"] / out["k0_excess"]
    out["peak_ratio_02"] = out["k0.2_peak_dfz"] / out["k0_peak_dfz"]
    out["excess_ratio_02"] = out["k0.2_excess"] / out["k0_excess"]
    return out


def step_manoeuvre(cfg):
    """step-ayd.yaml scaled to the size figures 26 and 29's axes give (:func:`step_from_axes`)."""
    man = load_manoeuvre(MANOEUVRES / "step-ayd.yaml")
    size = step_from_axes(cfg.vehicle.lateral.L, V30)[2]
    return man.scaled(size / man.signal.amplitude), size


def step_wheels(cfg, gains=(0.2, 0.3, 0.4)) -> dict:
    """Figure 28 alone: the left and right rear wheel loads of the step [N]."""
    man, _ = step_manoeuvre(cfg)
    runs, _ = _runs(cfg, man, gains)
    return {f"k{k:g}": (float(np.min(r.F_z_left)), float(np.max(r.F_z_left)),
                        float(np.min(r.F_z_right)), float(np.max(r.F_z_right)))
            for k, r in zip(gains, runs, strict=True)}


def steps(cfg) -> dict:
    """Figures 26-29 (step-ayd, scaled to the axes' size) and 30-31 (severe-step)."""
    out = {}
    man, out["step_size"] = step_manoeuvre(cfg)
    runs, metrics = _runs(cfg, man, (0.0, 0.2, 0.3, 0.4))
    for run, m in zip(runs, metrics, strict=True):
        tag = f"k{m.K_dtheta:g}"
        out[f"step_{tag}_min_steer_deg"] = math.degrees(float(np.min(run.delta_f)))
        out[f"step_{tag}_max_steer_deg"] = math.degrees(float(np.max(run.delta_f)))
        out[f"step_{tag}_overshoot"] = m.ay_overshoot_pct if m.ay_overshoot_pct is not None \
            else math.nan
        out[f"step_{tag}_peak_ay"] = m.peak_ay
        out[f"step_{tag}_min_ay"] = float(np.min(run.a_y))
        out[f"step_{tag}_min_inner"] = m.min_inner_wheel_load
        out[f"step_{tag}_peak_dfz"] = m.peak_dfz
        out[f"step_{tag}_rolled"] = float(m.rolled_over)
        out[f"step_{tag}_left"] = (float(np.min(run.F_z_left)), float(np.max(run.F_z_left)))
        out[f"step_{tag}_right"] = (float(np.min(run.F_z_right)), float(np.max(run.F_z_right)))
        out[f"step_{tag}_max_tilt_deg"] = math.degrees(float(np.max(run.theta)))
        out[f"step_{tag}_tilt_rise"] = _tilt_rise_time(run, 0.5)
        out[f"step_{tag}_energy"] = m.actuator_energy_kj
        out[f"step_{tag}_dpl_bar"] = float(np.mean(np.abs(run.dP_L))) / 1e5
    man = load_manoeuvre(MANOEUVRES / "severe-step.yaml")
    out["severe_size"] = man.signal.amplitude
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
        out[f"severe_{tag}_dpl_bar"] = float(np.mean(np.abs(run.dP_L))) / 1e5
    return out


def tilt_loop(cfg) -> dict:
    """Figure 12 and figures 14-19: the three chirps, the τ fit at ±10° and ±1°, unloaded, the
    chirps' peaks against the figures' axes, and the chirps run up to 10 Hz (section 5)."""

    out = {"tau_eq57": tilt_time_constant(cfg.vehicle.hydraulics)}
    full = compare_models(cfg, V30)
    small = compare_models(cfg, V30, tilt_amplitude=math.radians(1.0))
    unloaded_cfg = load_config(PAPER, [Override("nonlinear.actuator_load", "none", "script")])
    unloaded = compare_models(unloaded_cfg, V30)
    to10 = compare_models(cfg, V30, f1=10.0)
    for tag, c in (("", full), ("small_", small), ("unloaded_", unloaded), ("to10_", to10)):
        out[f"{tag}tau_best"] = c.tilt_fit.tau_best
        out[f"{tag}nrms_best"] = c.tilt_fit.nrms_best
        for case in c.cases:
            for k, v in case.nrms.items():
                out[f"{tag}{case.name}_{k}"] = v
    for case in full.cases:
        for k in ("a_y", "dF_z"):
            out[f"peak_{case.name}_{k}_lin"] = float(np.max(np.abs(getattr(case.linear, k))))
            out[f"peak_{case.name}_{k}_nl"] = float(np.max(np.abs(getattr(case.nonlinear, k))))
        out[f"dpl_{case.name}_bar"] = float(np.mean(np.abs(case.nonlinear.dP_L))) / 1e5
    return out


def compute() -> dict:
    """Everything the report needs."""
    # Figure 32 is the optimiser's gain at every speed: rows that miss the criterion keep the
    # least-rise gain here instead of the tables' default policy of holding a neighbour's.
    least = [Override("sweep.infeasible", "least-rise", "script")]
    paper, default = load_config(PAPER, least), load_config(DEFAULT, least)
    sched = sweep(paper)
    sched_default = sweep(default)

    # What `tiltgain sweep` writes (sweep.infeasible: hold, the files' default) for the same
    # two files: the rows that miss the criterion hold the gain at the feasibility boundary.
    held = {key: [(r.speed_kmh, r.K_dtheta, r.status) for r in sweep(load_config(path)).rows]
            for key, path in (("table", PAPER), ("table_default", DEFAULT))}
    res = {"readings": reading_effects(paper),
           "readings_f28": {r: reading_step_wheels(paper, r) for r, _, _ in READINGS},
           "linear": linear_results(paper), "eight": figure_of_eight(paper),
           **held,
           "steps": steps(paper), "tilt": tilt_loop(paper),
           "schedule": [(r.speed_kmh, r.K_dtheta, r.status, r.ay_steady_state)
                        for r in sched.rows],
           "schedule_default": [(r.speed_kmh, r.K_dtheta, r.status) for r in sched_default.rows],
           "static_rear": NonlinearVehicle(paper.vehicle, V30).rear_load,
           "paper_dpl_bar": (paper.vehicle.hydraulics.P_s
                             - (PAPER_KQ / paper.vehicle.hydraulics.C_e) ** 2) / 1e5}
    res["eight_default"] = figure_of_eight(default)
    return res


# --------------------------------------------------------------------------------------------
# The rows


def _k(res, kmh, which="schedule"):
    return next(r for r in res[which] if r[0] == kmh)


BY_CONSTRUCTION = {
    "f22_k0.4": "k30: the minimum gain meeting no-rise is ≈ 0.4, so 0.4 stays below the demand",
    "f22_flat": "k30: at the minimum no-rise gain the rise above DC is 0",
    "f22_order": "k30 and the criterion: a gain below the minimum rises, above it does not",
    "f24_brink": "the figure of eight is scaled by bisection until DTC reaches the brink",
}
"""Rows that hold by construction, with the reason."""


def evidence(key: str) -> str:
    """The row's :data:`EVIDENCE` class."""
    if key in BY_CONSTRUCTION:
        return "by construction"
    if key in CALIBRATED:
        return "calibration target"
    return "independent"


def _span(lo: float, hi: float, unit: str = "°") -> str:
    return f"{lo:.0f}..{hi:.0f}{unit}"


def rows(res) -> list[Row]:
    lin, e8, st, tl = res["linear"], res["eight"], res["steps"], res["tilt"]
    cal = lin["cal"]
    e8d = res["eight_default"]
    k30, k30d = _k(res, 30), _k(res, 30, "schedule_default")
    k10, k20, k120 = _k(res, 10), _k(res, 20), _k(res, 120)
    sched = res["schedule"]
    falling = all(b[1] < a[1] for a, b in zip(sched[2:], sched[3:], strict=False))
    neg = [r[0] for r in sched if r[3] <= 0]
    lo5, hi5, size = step_from_axes(PAPER_L, V30)

    def phase_row(key, fig, what, lo_key, hi_key, lo, hi):
        a, b = cal[lo_key], cal[hi_key]
        return Row(key, f"{what} phase (fig {fig})", f"inside the {lo:.0f}..{hi:.0f}° axis",
                   "figure axis", f"spans {_span(a, b)}", float(lo <= a and b <= hi), 1.0, 1.0,
                   "outside the axis")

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
            "the resonance is set by the calibrated σf and τ (docs/presets.md)"),
        Row("f20_freq", "DTC |ay/ayd| peak frequency (fig 20)", "between 1 and 2 Hz", "text",
            f"{lin['dtc_ay_peak_hz']:.2f} Hz", lin["dtc_ay_peak_hz"], 1.0, 2.0),
        Row("f20_min", "DTC smallest |ay/ayd|, 0.01-10 Hz (fig 20)", "above the −4 dB axis bottom",
            "figure axis", f"{cal['dtc_ay_min_db']:.2f} dB", cal["dtc_ay_min_db"], -4.0, 4.0,
            "the DTC response falls below the axis above its resonance"),
        phase_row("f20_phase", 20, "DTC ay/ayd", "dtc_ay_phase_min", "dtc_ay_phase_max",
                  -100.0, 50.0),
        Row("f21_peak", "DTC |ΔFz/ayd| peak level (fig 21)", "inside the 30..60 dB axis",
            "figure axis", f"{lin['dtc_dfz_peak_db']:.1f} dB re 1 N/(m/s²)",
            lin["dtc_dfz_peak_db"], 30.0, 60.0),
        Row("f21_freq", "DTC |ΔFz/ayd| peak frequency (fig 21)", "between 1 and 2 Hz", "text",
            f"{lin['dtc_dfz_peak_hz']:.2f} Hz", lin["dtc_dfz_peak_hz"], 1.0, 2.0),
        Row("f21_dc", "DTC |ΔFz/ayd| at DC (fig 21)", "inside the 30..60 dB axis", "figure axis",
            f"{lin['dfz_dc_db']:.1f} dB", lin["dfz_dc_db"], 30.0, 60.0),
        phase_row("f21_phase", 21, "DTC ΔFz/ayd", "dtc_dfz_phase_min", "dtc_dfz_phase_max",
                  -100.0, 200.0),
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
                       "gain still lets |ay/ayd| cross 0 dB"))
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
        phase_row("f22_phase", 22, "every line's ay/ayd", "all_ay_phase_min",
                  "all_ay_phase_max", -200.0, 50.0),
    ]
    for k in (0.2, 0.3, 0.4):
        t = f"k{k:g}"
        ratio = lin[t + "_dfz_principal_max"] / lin["dtc_dfz_principal_max"]
        out.append(Row(f"f23_{t}", f"SDTC Kδθ = {k:g}: peak |ΔFz/ayd| over 0.1-2 Hz / DTC's "
                       "(fig 23)", "below 1 (\"load transfer is also reduced over ... 0.1 - 2Hz\")",
                       "text", f"{ratio:.3f} (peak {lin[t + '_dfz_peak_db']:.1f} dB at "
                       f"{lin[t + '_dfz_peak_hz']:.2f} Hz)", ratio, 0.0, 0.999))
    out.append(phase_row("f23_phase", 23, "every line's ΔFz/ayd", "all_dfz_phase_min",
                         "all_dfz_phase_max", -100.0, 200.0))
    out += [
        Row("f32_low", "figure 32, low-speed end (10-20 km/h)",
            "≈0.45, a horizontal asymptote", "read off (approximate: axis top, text)",
            f"10 km/h {k10[1]:.3f} ({k10[2]}), 20 km/h {k20[1]:.3f} ({k20[2]})", k10[1],
            0.40, 0.50, "no gain meets the no-rise criterion at 10 km/h: the b·ṙ zero at V/b "
            "and the slow tyre-lag mode make |ay/ayd| rise whatever Kδθ is; the plateau is a "
            "choice the paper does not state (docs/model.md, \"The low-speed end\")"),
        Row("f32_high", "figure 32, high-speed end (120 km/h)", "≈0.05, a horizontal asymptote",
            "read off (approximate: axis bottom, text)",
            f"{k120[1]:.3f} ({k120[2]}); still falling", k120[1], 0.04, 0.07,
            f"under eq 6 the steady ay/ayd is ≤ 0 from {min(neg):g} km/h (the kinematic rear "
            "steer and camber outweigh L/V²), so no gain meets the criterion there and the "
            "gain keeps falling (docs/model.md, \"The high-speed end\")" if neg else ""),
        Row("f32_shape", "figure 32, shape from 30 km/h up", "falling with speed",
            "text", "falling at every step" if falling else "not monotonic", float(falling),
            1.0, 1.0, "the least-rise gains of the rows where no gain meets the criterion "
            "(under eq 6, from 60 km/h) do not fall monotonically"),
        Row("f24_brink", "figure of eight: DTC at the brink of lift-off (figs 24-25)",
            "\"would almost lead to the vehicle rolling over\"", "text",
            f"demand ±{e8['amplitude']:.2f} m/s² (bisection) gives min inner load "
            f"{e8['k0_min_inner']:.0f} N", e8["k0_min_inner"], 0.0, 2 * BRINK_LOAD),
        Row("f24_peak", "figure of eight: peak |ay| of DTC (fig 24)", "within the −4..3 m/s² axis",
            "figure axis", f"DTC {e8['k0_peak_ay']:.2f}, 0.2 {e8['k0.2_peak_ay']:.2f}, "
            f"0.4 {e8['k0.4_peak_ay']:.2f} m/s²", e8["k0_peak_ay"], 0.0, 4.0,
            f"to reach the brink our DTC needs a ±{e8['amplitude']:.1f} m/s² demand, and its ay "
            f"overshoots to {e8['k0_peak_ay']:.1f} m/s²; the axis (top 3, ticks of 1) puts the "
            "paper's DTC peak at 2-3 m/s²"),
        Row("f25_safe", "figure of eight: SDTC 0.4 keeps the inner wheel loaded (fig 25)",
            "\"the inner wheel load is still in a safe range\"", "text",
            f"0.2: {e8['k0.2_min_inner']:.0f} N, 0.4: {e8['k0.4_min_inner']:.0f} N "
            f"(static {res['static_rear']:.0f} N)", e8["k0.4_min_inner"],
            0.3 * res["static_rear"], math.inf),
        Row("c15", "≈15 %: load transfer of SDTC 0.4 / DTC, figure of eight at the brink",
            "≈0.15 (conclusions: \"approximately 15% of the original value\")", "text",
            f"peak |ΔFz| ratio {e8['peak_ratio']:.2f} (0.2: {e8['peak_ratio_02']:.2f}; default "
            f"file {e8d['peak_ratio']:.2f}); transient excess (peak − steady, a metric defined "
            f"after the fact) {e8['excess_ratio']:.2f} (default file "
            f"{e8d['excess_ratio']:.2f})", e8["peak_ratio"], 0.10, 0.20,
            "not reproduced: the steady cornering part of ΔFz is the same for every gain, so a "
            "peak ratio of 0.15 needs a steady part below 15 % of DTC's peak; ours is "
            f"{100 * (e8['k0.4_peak_dfz'] - e8['k0.4_excess']) / e8['k0_peak_dfz']:.0f} %. "
            "The excess ratio is shown, not checked: it was chosen after the result was known"),
        Row("f26_counter", "step in ayd: counter-steer at Kδθ = 0.4 (fig 26)",
            "2-4°: \"some counter-steering\", and figure 26's axis bottom −4° with 2° ticks "
            "(MATLAB's first tick below the smallest value)", "text; figure axis ticks",
            f"min δf: 0.2 {_z(st['step_k0.2_min_steer_deg']):.2f}°, 0.3 "
            f"{_z(st['step_k0.3_min_steer_deg']):.2f}°, 0.4 {st['step_k0.4_min_steer_deg']:.2f}°",
            st["step_k0.4_min_steer_deg"], -4.0, -2.0,
            "less counter-steer than the tick reading gives (a 2-4° dip at 0.4): the "
            "counter-steer is Kδθ times the tilt error while the tilt lags, so it depends on "
            "the tilt loop's lag τ, which the paper does not publish"),
        Row("f26_dtc", "step in ayd: DTC (figs 26-29)",
            "\"may have lead to the vehicle rolling over with the original control method\"",
            "text", ("rolls over" if st["step_k0_rolled"] else
                     f"survives, smallest rear wheel load {st['step_k0_min_inner']:.0f} N"),
            float(st["step_k0_rolled"] or st["step_k0_min_inner"] <= 2 * BRINK_LOAD), 1.0, 1.0,
            "DTC keeps both rear wheels loaded in this step"),
        Row("f26_steer", "step in ayd: largest δf, demand included (fig 26)",
            "within the 12° axis", "figure axis",
            f"demand {math.degrees(PAPER_L * size / V30 ** 2):.1f}°; δf 0.2 "
            f"{st['step_k0.2_max_steer_deg']:.1f}°, 0.4 {st['step_k0.4_max_steer_deg']:.1f}°",
            max(st[f"step_k{k:g}_max_steer_deg"] for k in (0.2, 0.3, 0.4)), 0.0, 12.0,
            "SDTC's steer overshoots the axis"),
        Row("f27_overshoot", "step in ayd: ay overshoot falls with the gain (fig 27)",
            "\"reducing over-shoot in the lateral acceleration\"", "text",
            f"0.2 {st['step_k0.2_overshoot']:.0f} %, 0.3 {st['step_k0.3_overshoot']:.0f} %, "
            f"0.4 {st['step_k0.4_overshoot']:.0f} %",
            float(st["step_k0.2_overshoot"] > st["step_k0.3_overshoot"]
                  > st["step_k0.4_overshoot"]), 1.0, 1.0),
        Row("f27_peak", "step in ayd: ay range (fig 27)", "within the −2..5 m/s² axis",
            "figure axis", f"0.2 {st['step_k0.2_min_ay']:.2f}..{st['step_k0.2_peak_ay']:.2f}, "
            f"0.4 {st['step_k0.4_min_ay']:.2f}..{st['step_k0.4_peak_ay']:.2f} m/s²",
            float(all(-2.0 <= st[f"step_k{k:g}_min_ay"] and st[f"step_k{k:g}_peak_ay"] <= 5.0
                      for k in (0.2, 0.3, 0.4))), 1.0, 1.0,
            f"at Kδθ = 0.2 our ay overshoots to {st['step_k0.2_peak_ay']:.1f} m/s² on the "
            f"{st['step_size']:g} m/s² step, above the axis top"),
        Row("f28_dfz", "step in ayd: load transfer falls with the gain (fig 28)",
            "\"an even smaller load transfer\"", "text",
            f"peak |ΔFz| 0.2 {st['step_k0.2_peak_dfz']:.0f}, 0.3 {st['step_k0.3_peak_dfz']:.0f}, "
            f"0.4 {st['step_k0.4_peak_dfz']:.0f} N",
            float(st["step_k0.2_peak_dfz"] > st["step_k0.3_peak_dfz"]
                  > st["step_k0.4_peak_dfz"]), 1.0, 1.0),
        Row("f28_range", "step in ayd: a rear wheel's load (fig 28, \"left wheel\")",
            "within the 600..2200 N axis (for either of our wheels: the paper's sign "
            "convention for left is not stated)", "figure axis",
            "left " + ", ".join(f"{k:g} {st[f'step_k{k:g}_left'][0]:.0f}.."
                                f"{st[f'step_k{k:g}_left'][1]:.0f}" for k in (0.2, 0.3, 0.4))
            + " N; right " + ", ".join(f"{k:g} {st[f'step_k{k:g}_right'][0]:.0f}.."
                                       f"{st[f'step_k{k:g}_right'][1]:.0f}"
                                       for k in (0.2, 0.3, 0.4)) + " N",
            float(any(all(600.0 <= st[f"step_k{k:g}_{w}"][0]
                          and st[f"step_k{k:g}_{w}"][1] <= 2200.0 for k in (0.2, 0.3, 0.4))
                      for w in ("left", "right"))), 1.0, 1.0,
            f"the step is the paper's size (≈{size:g} m/s², from the axes of figures 26 and 29, "
            "not harsher than the paper's): our vehicle transfers more load than the paper's "
            "(the same excess as rows f15_amp and f17_amp; no reading of eqs 30-35 the text "
            "supports removes it: \"Readings of eqs 30-35\" below)"),
        Row("f29_tilt", "step in ayd: tilt faster with the gain (fig 29)",
            "\"a faster response in the tilt angle\"", "text",
            f"90 % tilt after 0.2 {st['step_k0.2_tilt_rise']:.2f} s, 0.3 "
            f"{st['step_k0.3_tilt_rise']:.2f} s, 0.4 {st['step_k0.4_tilt_rise']:.2f} s",
            float(st["step_k0.2_tilt_rise"] >= st["step_k0.3_tilt_rise"]
                  >= st["step_k0.4_tilt_rise"]), 1.0, 1.0,
            "the tilt loop itself does not see the steering; only the lower actuator load "
            "under SDTC speeds it up"),
        Row("f29_max", "step in ayd: largest tilt (fig 29)", "within the 30° axis",
            "figure axis", ", ".join(f"{k:g} {st[f'step_k{k:g}_max_tilt_deg']:.1f}°"
                                     for k in (0.2, 0.3, 0.4)),
            max(st[f"step_k{k:g}_max_tilt_deg"] for k in (0.2, 0.3, 0.4)), 0.0, 30.0,
            "the non-linear tilt overshoots its demand θd = ayd/g by under 1°, and the two "
            "axes' readings leave only 5.05-5.14 m/s² for the step: at the edge of the "
            "reading, not a model difference"),
        Row("f30_survive", "severe step, Kδθ = 0.4: no roll-over (figs 30-31)",
            "survives (\"extended stability\")", "text",
            "survives" if not st["severe_k0.4_rolled"] else
            f"rolls over at {st['severe_k0.4_roll_time']:.2f} s",
            1.0 - st["severe_k0.4_rolled"], 1.0, 1.0),
        Row("f31_inner", "severe step, Kδθ = 0.4: smallest inner wheel load (fig 31)",
            "\"almost reaches zero\"", "text",
            f"{st['severe_k0.4_min_inner']:.0f} N, lifted for "
            f"{st['severe_k0.4_lift_time']:.2f} s", st["severe_k0.4_min_inner"], 0.0,
            0.15 * res["static_rear"]),
        Row("f30_ay", "severe step, Kδθ = 0.4: peak ay (fig 30)", "around 8 m/s²", "text",
            f"{st['severe_k0.4_peak_ay']:.2f} m/s² (demand {st['severe_size']:g} m/s²)",
            st["severe_k0.4_peak_ay"], 7.0, 9.0,
            f"our demand is {st['severe_size']:g} m/s², inside what figure 31's tilt axis "
            "allows (7.3-8.6 m/s²); the kinematic law reaches only 69 % of the demand at "
            "30 km/h in steady state"),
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
        Row("s34_pressure", "section 3.4: load pressure at the operating point",
            f"≈{res['paper_dpl_bar']:.0f} bar: Kq = 5.504e-4 is eq 39 at the \"averages from a "
            "non-linear simulation\", ΔPLo = Ps − (Kq/Ce)²", "text, eq 39",
            "mean |P1 − P2|: figure of eight DTC "
            f"{e8['k0_dpl_bar']:.0f}, 0.4 {e8['k0.4_dpl_bar']:.0f}; step 0.4 "
            f"{st['step_k0.4_dpl_bar']:.0f}; severe 0.4 {st['severe_k0.4_dpl_bar']:.0f}; "
            f"chirps {tl['dpl_steer_bar']:.0f} / {tl['dpl_tilt_bar']:.0f} / "
            f"{tl['dpl_combined_bar']:.0f} bar",
            max(e8["k0_dpl_bar"], e8["k0.4_dpl_bar"], st["step_k0.4_dpl_bar"],
                st["severe_k0.4_dpl_bar"]), 0.5 * res["paper_dpl_bar"],
            1.5 * res["paper_dpl_bar"],
            "our runs average a fifth or less of the implied load pressure: the paper's "
            "averaged operating point is not one these manoeuvres reach in our model; the "
            "preset keeps Kq at the valve's null (docs/tilt-loop.md)"),
        Row("f12_tau", "figure 12: first-order fit of the non-linear tilt at the paper's ±10°",
            "a good fit with the design's τ", "text",
            f"best τ {tl['tau_best']:.3f} s vs eq 57 {tl['tau_eq57']:.3f} s "
            f"({100 * (tl['tau_best'] / tl['tau_eq57'] - 1):+.1f} %), NRMS of that fit "
            f"{tl['nrms_best']:.3f}; at ±1° (not in the paper) {tl['small_tau_best']:.3f} s; "
            f"unloaded actuator {tl['unloaded_tau_best']:.3f} s",
            tl["tau_best"] / tl["tau_eq57"], 0.95, 1.05,
            "at ±10° the cabin's gravity moment loads the actuator and the cabin sits on its "
            "oil column (≈5 Hz): not a first-order lag (docs/tilt-loop.md)"),
        Row("f14", "steer chirp ±45°: ay and ΔFz, linear vs non-linear (figs 14-15)",
            "\"very close\"", "text", f"NRMS ay {tl['steer_a_y']:.3f}, ΔFz {tl['steer_dF_z']:.3f}",
            max(tl["steer_a_y"], tl["steer_dF_z"]), 0.0, 0.2, "the load-transfer fit"),
        Row("f16", "tilt chirp ±10°: ay, linear vs non-linear (fig 16)", "\"a good match\"",
            "text", f"NRMS ay {tl['tilt_a_y']:.3f}, ΔFz {tl['tilt_dF_z']:.3f}, tilt "
            f"{tl['tilt_theta']:.3f}; unloaded actuator {tl['unloaded_tilt_a_y']:.3f}, "
            f"{tl['unloaded_tilt_dF_z']:.3f}, {tl['unloaded_tilt_theta']:.3f}", tl["tilt_a_y"],
            0.0, 0.3, "the load on the actuator (docs/tilt-loop.md): with the linear model's "
            "unloaded actuator the error falls to the figures after \"unloaded\""),
        Row("f18", "combined chirp: ay and ΔFz (figs 18-19)", "\"a reasonable match\"", "text",
            f"NRMS ay {tl['combined_a_y']:.3f}, ΔFz {tl['combined_dF_z']:.3f}",
            max(tl["combined_a_y"], tl["combined_dF_z"]), 0.0, 0.4, "the load-transfer fit"),
        Row("f5_10hz", "the three chirps run to 10 Hz: linear vs non-linear",
            "\"a good fit was found up to frequencies of 10Hz\"", "text, section 5",
            f"NRMS ay / ΔFz: steer {tl['to10_steer_a_y']:.3f} / {tl['to10_steer_dF_z']:.3f}, "
            f"tilt {tl['to10_tilt_a_y']:.3f} / {tl['to10_tilt_dF_z']:.3f}, combined "
            f"{tl['to10_combined_a_y']:.3f} / {tl['to10_combined_dF_z']:.3f}",
            max(tl[f"to10_{c}_{k}"] for c in ("steer", "tilt", "combined")
                for k in ("a_y", "dF_z")), 0.0, 0.3,
            "the tilt loop's mismatch grows with frequency (the cabin on its oil column, "
            "docs/tilt-loop.md)"),
    ]
    for key, (name, case, top, unit) in FIG_AXES.items():
        fig = int(key[1:])
        lin_pk, nl_pk = tl[f"peak_{case}_{name}_lin"], tl[f"peak_{case}_{name}_nl"]
        label = "ay" if name == "a_y" else "ΔFz"
        fmt = ".2f" if name == "a_y" else ".0f"
        out.append(Row(f"{key}_amp", f"{case} chirp: peak |{label}| (fig {fig})",
                       f"within the ±{top:g} {unit} axis", "figure axis",
                       f"linear {lin_pk:{fmt}}, non-linear {nl_pk:{fmt}} {unit} "
                       f"({100 * max(lin_pk, nl_pk) / top:.0f} % of the axis top)",
                       max(lin_pk, nl_pk), 0.0, top,
                       "more load transfer per input than the paper's vehicle: no reading of "
                       "eqs 30-35 the text supports removes it (\"Readings of eqs 30-35\")"
                       if name == "dF_z" else "larger response than the paper's"))
    return out


# --------------------------------------------------------------------------------------------
# Output


def figure32(res, path: Path) -> None:
    """Figure 32: the tool's schedules with the paper's curve (approximate) overlaid."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.9), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    fig.subplots_adjust(left=0.12, right=0.97, bottom=0.31, top=0.93)
    px, py = zip(*FIG32_READ_OFF, strict=True)
    ax.plot(px, py, "k--", lw=1.5, label="paper, figure 32 (approximate, from the text)")
    for key, style, label in (("schedule", "C0", "paper preset (kinematic law, eq 6)"),
                              ("schedule_default", "C1", "default (compensated law)")):
        sp = np.array([r[0] for r in res[key]])
        k = np.array([r[1] for r in res[key]])
        ok = np.array([r[2] == "ok" for r in res[key]])
        ax.plot(sp, k, "-", color=style, lw=1.2,
                label=f"{label}: optimiser's gain (least-rise where none meets it)")
        ax.plot(sp[ok], k[ok], "o", color=style)
        ax.plot(sp[~ok], k[~ok], "o", mfc="white", color=style)
        table = [r for r in res["table" + key.removeprefix("schedule")] if r[2] == "held"]
        if table:
            ax.plot([r[0] for r in table], [r[1] for r in table], "s", color=style, mfc="none",
                    ms=8, label=f"{label}: held value `sweep` writes there")
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("Kδθ [rad/rad]")
    ax.set_ylim(0.0, 1.05)
    ax.set_xlim(0, 120)
    ax.grid(True, alpha=0.3)
    # below the axes, outside the data
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
    ax.set_title("Figure 32: steering gain against speed (open circles: least-rise rows, no "
                 "gain meets the criterion)", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", metadata={"Software": None})


def markdown(res, table: list[Row]) -> str:
    lin, e8, st = res["linear"], res["eight"], res["steps"]
    n_agree = sum(r.agree for r in table)
    by = {e: [r for r in table if evidence(r.key) == e] for e in EVIDENCE}
    n_ind = sum(r.agree for r in by["independent"])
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
        f"{n_agree} of {len(table)} rows agree; **{n_ind} of the {len(by['independent'])} "
        "independent rows agree** (independent agreements: the evidence). The other "
        f"agreements are {sum(r.agree for r in by['calibration target'])} calibration targets "
        f"(of {len(by['calibration target'])}: the constraints "
        "`docs/scripts/calibrate_preset.py` fitted σf and τ to) and "
        f"{sum(r.agree for r in by['by construction'])} rows true by construction (of "
        f"{len(by['by construction'])}).",
        "",
        "| key | result | paper | source | evidence | tool | bounds for *agree* | verdict | "
        "cause of a difference |",
        "|---|---|---|---|---|---|---|---|---|",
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
                                 evidence(r.key), cell(r.tool), b, verdict,
                                 "" if r.agree else cell(r.cause), ""]).strip())
    lines += [
        "",
        "Boolean rows (bounds *true*) check an ordering or an event; their tool value is 1 when "
        "it holds. *agree (edge)*: inside the bounds but within 5 % of their width from one of "
        "them, a weak agreement. *Evidence*: *calibration target*, a constraint the "
        "unpublished σf and τ were fitted to (`docs/presets.md`); *by construction*: "
        + "; ".join(f"{k} ({why})" for k, why in BY_CONSTRUCTION.items()) + ".",
        "",
        "## Manoeuvre sizes, read from the figures' axes",
        "",
        "The paper gives the manoeuvres' energies, not their sizes. MATLAB puts an axis end at "
        "the first tick beyond the curves, so an axis top bounds the largest value plotted "
        "from above and the tick below it bounds it from below:",
        "",
        f"- **Step (figures 26-29): ayd ≈ {st['step_size']:g} m/s².** Figure 26 draws the "
        "demand δd = L·ayd/V² (eq 6) under a 12° top with 2° ticks: ayd in "
        f"{math.radians(10) * V30 ** 2 / PAPER_L:.2f}-"
        f"{math.radians(12) * V30 ** 2 / PAPER_L:.2f} m/s². Figure 29's tilt settles at "
        "θd = ayd/g (Kθ = 1) under a 30° top with 5° ticks: ayd in "
        f"{math.radians(25) * G:.2f}-{math.radians(30) * G:.2f} m/s². Both hold for "
        f"{step_from_axes(PAPER_L, V30)[0]:.2f}-{step_from_axes(PAPER_L, V30)[1]:.2f} m/s²; "
        f"the rows use {st['step_size']:g} m/s² (`step-ayd.yaml`'s 4 m/s² step scaled).",
        f"- **Severe step (figures 30-31): {st['severe_size']:g} m/s²** (`severe-step.yaml`): "
        "figure 31's tilt axis tops at 50° with 7.5° ticks, so ayd = g·θ in "
        f"{math.radians(42.5) * G:.2f}-{math.radians(50) * G:.2f} m/s², and the text says "
        "\"around 8m/s2\".",
        f"- **Figure of eight (figures 24-25): ±{e8['amplitude']:.2f} m/s²**, scaled by "
        "bisection to the text's \"brink of roll-over\" for DTC (row f24_brink).",
        "",
        "## Readings of eqs 30-35 and the load-transfer excess",
        "",
        "Our ΔFz exceeds figure 15's and 17's axes (rows f15_amp, f17_amp) and figure 28's "
        "(row f28_range). Eqs 30-35 can be read more than one way; each reading the text "
        "allows, with its effect (figure 21: DTC's peak |ΔFz/ayd| on its 30..60 dB axis; "
        "figures 15 and 17: the linear model's ΔFz amplitude in the steer and tilt chirps, peak "
        "gain over 0.1-2 Hz times the input, on their ±800 N axes; figure 28: the non-linear "
        "step's left wheel load range on its 600..2200 N axis, with the non-linear model "
        "read the same way, term for term: `nonlinear_reading` in the script):",
        "",
        "| reading | what the text says | fig 21 peak [dB] | fig 15 ΔFz [N] | fig 17 ΔFz [N] "
        "| fig 28 left wheel 0.2 / 0.4 [N] |",
        "|---|---|---|---|---|---|",
    ]
    f28 = res["readings_f28"]
    for name, what, support in READINGS:
        e = res["readings"][name]
        w = f28[name]
        cell28 = (f"{w['k0.2'][0]:.0f}..{w['k0.2'][1]:.0f} / {w['k0.4'][0]:.0f}.."
                  f"{w['k0.4'][1]:.0f}")
        lines.append(f"| {name}: {what} | {support} | {e['f21_db']:.1f} | {e['f15_n']:.0f} | "
                     f"{e['f17_n']:.0f} | {cell28} |")
    lines += [
        "",
        "Adopted: the `tool` reading only, the one the text supports. "
        + "; ".join(
            f"`{n}` puts figure 15 at {res['readings'][n]['f15_n']:.0f} N and figure 17 at "
            f"{res['readings'][n]['f17_n']:.0f} N"
            for n, _, _ in READINGS if n != "tool")
        + " (the axes: ±800 N): no reading brings both inside. `mf` and `hr_theta` change "
        "single terms of eqs 31-32 and 34-36, in the linear model (`reading_blocks` in the "
        "script) and in the non-linear one (`nonlinear_reading`: eq 31's gravity term and "
        "eq 32's cabin arm of the cabin equation, or eq 34's rear arm); `Ic_axis` is a "
        "parameter of both. Figure 28 under each: "
        + "; ".join(
            f"`{n}` {f28[n]['k0.2'][0]:.0f}..{f28[n]['k0.2'][1]:.0f} N at 0.2"
            for n, _, _ in READINGS)
        + " (the axis: 600..2200 N).",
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
        f"Figures 26-29: `step-ayd.yaml` scaled to an ideal {st['step_size']:g} m/s² step "
        "(above). Figures 30-31: `severe-step.yaml` (8 m/s², 0.2 s rise). Figure 12 and "
        "14-19: `tiltgain compare-models`' three chirps (0.1-2 Hz; row f5_10hz to 10 Hz).",
        "",
        "## Figure 32",
        "",
        "![figure 32](figures/figure32.png)",
        "",
        "The optimiser's gain at each speed (`--infeasible least-rise`; * marks a least-rise "
        "row, where no gain meets the criterion), paper preset: " + ", ".join(
            f"{s:g} km/h {k:.3f}{'' if st == 'ok' else '*'}" for s, k, st, _ in res["schedule"])
        + ". The default file's: " + ", ".join(
            f"{s:g} km/h {k:.3f}{'' if st == 'ok' else '*'}"
            for s, k, st in res["schedule_default"]) + ".",
        "",
        "These are not the tables `tiltgain sweep` writes: by default (`sweep.infeasible: "
        "hold`) a row that misses the criterion holds the gain at the feasibility boundary "
        "(status held, the squares). The paper preset's table: " + ", ".join(
            f"{s:g} km/h {k:.3f}{'' if st == 'ok' else ' ' + st}" for s, k, st in res["table"])
        + ". The default file's table: " + ", ".join(
            f"{s:g} km/h {k:.3f}{'' if st == 'ok' else ' ' + st}"
            for s, k, st in res["table_default"]) + ".",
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
